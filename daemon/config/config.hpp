// seamposd configuration: the TOML file (docs/configuration.md) overlaid with
// command-line options. Every error names the file, line and key.
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "drivers/registry.hpp"
#include "engine/engine.hpp"

namespace seampos::daemon {

inline constexpr std::string_view kDefaultApMapFile = "/var/lib/seampos/apmap.sqlite";

struct DaemonSettings {
    std::string socket = "/run/seampos/seampos.sock";
    std::string socket_group;            // empty: keep the daemon's group
    std::uint32_t socket_mode = 0660;
    std::string tcp;                     // "ADDR:PORT"; empty: no TCP listener
    bool tcp_allow_remote = false;       // a non-loopback ADDR needs this set
    std::string log_level = "info";
    double client_stall_timeout_s = 5.0;         // no write progress for this long: drop
    std::uint64_t client_queue_max_bytes = 4u << 20;  // output queue bound: drop above
    std::uint64_t client_high_water_bytes = 256u << 10;  // --fast backpressure threshold
    int max_clients = 64;
    int max_bad_requests = 3;            // consecutive bad requests before closing
    // The AP map's SQLite file (docs/ap-map.md); empty: no persistence. The
    // default is the systemd StateDirectory; when it is the default and its
    // folder is missing (a user's demo or replay run), the map is simply off.
    std::string ap_map = std::string(kDefaultApMapFile);
    bool ap_map_given = false;           // set in the file or on the command line
};

struct ReplaySettings {
    std::string dir;  // empty: no replay
    double rate = 1.0;
    bool fast = false;
    bool wait_client = false;
    std::string device;  // recording device; empty: the first in the manifest
};

struct RecordSettings {
    std::string dir;  // empty: do not record
    double flush_interval_s = 1.0;
};

// One [[source]] table, with where each of its keys was written, so an option
// the driver rejects when it opens the device is still reported by line.
struct SourceConfig {
    drivers::DriverSpec spec;
    bool device_given = false;  // `device` was written (else assign_default_devices names it)
    std::uint32_t line = 0;
    std::map<std::string, std::uint32_t> key_lines;
};

// A key written under the name it had before a rename: still read (for one
// release), and the daemon logs this so the file can be updated.
struct ConfigWarning {
    std::string file;
    std::uint32_t line = 0;
    std::string key;                    // the old dotted key, as written
    std::vector<std::string> new_keys;  // what it is now (two when one old key set two fields)
    std::string message() const;        // "file:line: key 'old' is deprecated: write 'new' ..."
};

struct Config {
    std::filesystem::path file;  // where it was read from (empty: defaults only)
    std::vector<ConfigWarning> warnings;  // old key names read from the file
    DaemonSettings daemon;
    engine::EngineConfig engine;
    std::vector<SourceConfig> sources;
    ReplaySettings replay;
    RecordSettings record;
};

struct ConfigError : std::runtime_error {
    ConfigError(std::string file_, std::uint32_t line_, std::string key_, const std::string& why);
    std::string file;
    std::uint32_t line;  // 0 when not known
    std::string key;     // dotted path, e.g. "engine.gnss.uere_m"
};

// Parses TOML text; `file` is only used in messages. Throws ConfigError, also
// when the engine refuses the settings (engine::EngineConfig::validate).
Config parse_config(std::string_view text, const std::string& file);
// Reads and parses a file. Throws ConfigError (also for a missing file).
Config load_config(const std::filesystem::path& file);

// Validates the cross-field rules that hold whatever the source of the values
// (file or command line): levels, modes, rates. Throws ConfigError with line 0.
void validate(const Config& config);

// pps-kernel, pps-gpio: sources whose edges join a receiver's device id.
bool is_pps_driver(std::string_view driver);
// Names the sources without an explicit device: receivers gnss0, gnss1, ... in
// order; PPS sources the first receiver's device (gnss0 when there is none).
void assign_default_devices(std::vector<SourceConfig>& sources);
// Two receivers, or two PPS sources, with one device id: ConfigError at the second.
void check_device_ids(const std::vector<SourceConfig>& sources, const std::string& file);

// "trace" ... "off", as spdlog names them; false for anything else.
bool is_log_level(std::string_view level);

}  // namespace seampos::daemon
