// Each engine fix scored against truth at its own time, with the Cramér-Rao
// bound of its epoch (docs/eval.md): for GNSS, σ_UERE of the zone the device
// is in (the recording's scenario.toml) times the HDOP of the sky the fix used.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "tools/eval/eval_metrics.hpp"
#include "tools/eval/eval_replay.hpp"
#include "tools/eval/eval_truth.hpp"
#include "tools/sim/scenario.hpp"
#include "tools/sim/world.hpp"

namespace seampos::eval {

// The noise the recording was made with, from its scenario.toml: the
// simulator's own per-zone GNSS model (sim::zone_model), so the realistic error
// model's near-wall UERE is the one the recording has. Without a scenario: none.
struct NoiseModel {
    std::shared_ptr<const sim::World> world;
    sim::ErrorModel error_model = sim::ErrorModel::Thesis;
    // 1σ UERE at a true position and zone; empty where the receiver has no fix.
    std::optional<double> gnss_uere_m(const std::string& zone, const Eigen::Vector2d& truth_m) const;
    // WiFi fixes (docs/eval.md): the scenario's timing σ and the true APs.
    std::shared_ptr<const sim::Scenario> scenario;
    std::map<std::string, Eigen::Vector3d> ap_truth;  // upper-case bssid → ENU
    bool wifi_device_bias = false;                    // the engine estimates a device clock bias
};

// HDOP of the sky a GNSS fix used: its epoch's geometry (GSV azimuth/elevation of
// the satellites GSA marks used), else the newest earlier geometry, else the
// receiver's reported HDOP. Empty when there is none of these.
std::optional<double> fix_hdop(const FixRecord& r);

struct ScoreCounts {
    std::uint64_t scored = 0;
    std::uint64_t outside_truth = 0;   // no truth at the fix's time (before/after the track)
    std::uint64_t undated = 0;         // no UTC time for the fix
    std::uint64_t filtered = 0;        // source not among the modules asked for
};

enum class FixSet : std::uint8_t {
    Published,  // DeviceRun::fixes: what the engine published (overall, zones, devices)
    Modules,    // DeviceRun::module_fixes: every module's own fixes (by_module)
};

// modules: the sources to keep (engine names: gnss, wifi, sils, sils+ap, unils); empty = all.
// Bounds: GNSS σ_UERE·HDOP; WiFi wifi_fix_bound (eval_aps.hpp) of the beacons it heard.
std::vector<ScoredFix> score_fixes(const ReplayRun& run, const std::map<std::string, DeviceTruth>& truth,
                                   const NoiseModel& noise, const std::vector<std::string>& modules,
                                   ScoreCounts& counts, FixSet set = FixSet::Published);

}  // namespace seampos::eval
