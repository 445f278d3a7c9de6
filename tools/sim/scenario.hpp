// A simulation scenario: the world (area, walls, zones, access points), the
// devices and how they move, and each source's error model. Loaded from a TOML
// file in scenarios/ (docs/simulator.md documents every key). Plain data.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "drivers/replay/recording.hpp"
#include "tools/sim/bt_spec.hpp"
#include "tools/sim/gnss_spec.hpp"
#include "tools/sim/imu_spec.hpp"
#include "tools/sim/wifi_spec.hpp"

namespace seampos::sim {

// A scenario file that cannot be used; the message names file and key.
struct ScenarioError : std::runtime_error {
    using std::runtime_error::runtime_error;
};

struct Wall {
    Eigen::Vector2d a_m = Eigen::Vector2d::Zero();  // ENU east/north of one end
    Eigen::Vector2d b_m = Eigen::Vector2d::Zero();
    std::string type = "thick";                      // "thick" | "thin" (COST-231 L_w1 / L_w2)
};

// A named area (polygon, ENU metres). A point outside every zone is "outdoor".
struct Zone {
    std::string name;  // "1-wall", "2-walls", "3-walls", or any label
    std::vector<Eigen::Vector2d> polygon_m;
};

struct Motion {
    enum class Kind : std::uint8_t { Static, Waypoints, Random };
    Kind kind = Kind::Static;
    std::vector<Eigen::Vector2d> waypoints_m;  // Static: [0] is the position
    std::vector<double> pause_s;               // per waypoint (Waypoints), may be shorter
    bool loop = false;                         // Waypoints: start over at the end
    double speed_mps = 1.0;
    double start_s = 0.0;                      // stands at the first point until then
    // Random: random waypoints uniformly inside this box, walked at speed_mps
    Eigen::Vector2d box_min_m = Eigen::Vector2d::Zero();
    Eigen::Vector2d box_max_m = Eigen::Vector2d::Zero();
    double random_pause_s = 0.0;
};

struct DeviceSpec {
    std::string id;
    std::string bd_addr;   // "00:5E:A0:00:00:01"; generated from the index when not given
    std::string wifi_mac;  // generated likewise
    Motion motion;
    double height_m = 1.2;
    std::int64_t mono_start_ns = 0;  // CLOCK_MONOTONIC at scenario start (generated if 0)
    double clock_drift_ppm = 0.0;    // device oscillator error (generated if not given)
    bool clock_drift_set = false;    // clock_drift_ppm was given (so 0 means exactly 0)
    bool has_gnss = true;
    bool has_wifi = true;
    bool has_bt = true;
    bool has_imu = true;
};

struct ApSpec {
    std::string bssid;  // "02:5E:A0:00:01:01"
    std::string ssid;
    Eigen::Vector3d position_m = Eigen::Vector3d::Zero();  // ENU
    double clock_offset_ppm = 0.0;  // deterministic AP clock rate error (thesis: 3, 6, 9, 12)
    int channel = 6;
    double tx_power_dbm = 20.0;
    int beacon_interval_tu = 100;  // 1 TU = 1024 us
    bool ftm_responder = true;     // answers FTM requests when [wifi] ftm is on (docs/sim-wifi.md)
};

// COST-231 multi-wall model (thesis eq 5.1): L = L_FS + L_c + sum k_wi L_wi.
struct RadioSpec {
    double lc_db = 40.0;
    double thick_wall_db = 6.9;
    double thin_wall_db = 3.4;
};

// One row of the thesis's own result table for this scenario.
struct ThesisRow {
    std::string label;   // e.g. "single phone, test 1, GNSS time"
    std::string metric;  // e.g. "ap_error_mean_m"
    double value = 0.0;
};

struct Scenario {
    std::string name;        // file stem, e.g. "table4-1-single-gnss"
    std::string title;
    std::string reproduces;  // "thesis Table 4-1", "§3.5.2", ...
    std::string notes;
    double duration_s = 60.0;
    double truth_rate_hz = 10.0;  // truth.csv rows per device per second
    ErrorModel error_model = ErrorModel::Thesis;  // `--error-model` overrides
    std::uint64_t seed = 1;  // default seed; --seed overrides
    std::int64_t utc_start_ns = 1'428'912'000'000'000'000;  // 2015-04-13T08:00:00Z
    drivers::replay::GeoOrigin origin{51.99900, -0.98700, 146.0};
    std::vector<Wall> walls;
    std::vector<Zone> zones;
    std::vector<ApSpec> aps;
    std::vector<DeviceSpec> devices;
    RadioSpec radio;
    GnssSpec gnss;
    WifiSpec wifi;
    BtSpec bt;
    ImuSpec imu;
    std::vector<ThesisRow> thesis;
    std::string toml_text;  // the merged scenario, re-serialised; copied into the recording
    std::filesystem::path file;
};

// Loads a scenario file. `base = "other"` in it loads that scenario (same
// folder) first and merges this file's tables over it, key by key.
Scenario load_scenario(const std::filesystem::path& file);
Scenario parse_scenario(std::string_view toml_text, const std::string& where,
                        const std::filesystem::path& dir_for_base = {});

// The folders searched for scenarios by name: $SEAMPOS_SCENARIO_DIR, the source
// tree's scenarios/ (when run from a build tree), the installed share/seampos/scenarios.
std::vector<std::filesystem::path> scenario_search_path();
// A path to a file, or a bundled scenario's name. Throws ScenarioError naming the folders tried.
std::filesystem::path find_scenario(const std::string& file_or_name);
struct ScenarioListing {
    std::string name;
    std::string title;
    std::string reproduces;
};
std::vector<ScenarioListing> list_scenarios();

// Name of the file a recording keeps its scenario in (for seampos eval).
inline constexpr const char* kScenarioCopy = "scenario.toml";

}  // namespace seampos::sim
