// seamposd's command line (CLI11). Every option maps onto a config key, and the
// command line wins over the file; SIGHUP re-applies it over the re-read file.
#pragma once

#include <optional>
#include <string>
#include <variant>

#include "daemon/config/config.hpp"

namespace seampos::daemon {

inline constexpr const char* kDefaultConfigFile = "/etc/seampos/seampos.toml";

struct CliOptions {
    std::optional<std::string> config_file;  // --config; else kDefaultConfigFile if it exists
    std::optional<std::string> socket;
    std::optional<std::string> tcp;
    std::optional<std::string> replay_dir;
    std::optional<double> rate;
    bool fast = false;
    bool wait_client = false;
    std::optional<std::string> record_dir;
    std::optional<std::string> nmea_tty;  // PATH[:BAUD]
    std::optional<std::string> gpsd;      // HOST[:PORT], a [[source]] of driver gpsd
    std::optional<std::string> log_level;
    std::optional<std::string> ap_map;    // --ap-map PATH; "" turns the map off
    bool foreground = false;
};

// Parses argv. Returns an exit status instead when the program should stop now
// (--help, --version, or a usage error, already printed).
std::variant<CliOptions, int> parse_cli(int argc, const char* const* argv);

// Reads the config file the options name (or the default one, if present),
// applies the options over it and validates the result. Throws ConfigError.
Config build_config(const CliOptions& options);

// The command-line part alone (exposed for tests).
void apply_cli(Config& config, const CliOptions& options);

// "HOST[:PORT]" (IPv6 as "[ADDR]:PORT") as the gpsd driver's host and port
// options. Throws ConfigError (key "--gpsd") for an empty host or a bad port.
drivers::DriverSpec gpsd_spec(const std::string& arg);

}  // namespace seampos::daemon
