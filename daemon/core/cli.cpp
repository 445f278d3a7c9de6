// Command-line parsing and the merge of command line over config file.
#include "daemon/core/cli.hpp"

#include <spdlog/spdlog.h>

// GCC 12 reports a false -Wnull-dereference inside CLI11's header-only string
// functions (inlined std::vector<std::string> growth); it is not in our code.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wnull-dereference"
#endif
#include <CLI/CLI.hpp>

#include <filesystem>
#include <iostream>

#include "daemon/socket/protocol.hpp"

namespace seampos::daemon {
namespace {

void add_options(CLI::App& app, CliOptions& o, bool& version) {
    app.add_option("--config", o.config_file, "Config file (default /etc/seampos/seampos.toml if present)");
    app.add_option("--socket", o.socket, "Unix socket path [daemon.socket]");
    app.add_option("--tcp", o.tcp, "Also listen on TCP ADDR:PORT, loopback only by default [daemon.tcp]");
    auto* replay = app.add_option("--replay", o.replay_dir, "Replay a recording folder instead of hardware [replay.dir]");
    auto* rate = app.add_option("--rate", o.rate, "Replay speed, recorded seconds per second [replay.rate]")
                     ->check(CLI::PositiveNumber);
    auto* fast = app.add_flag("--fast", o.fast, "Replay as fast as clients read [replay.fast]");
    rate->excludes(fast);
    rate->needs(replay);
    fast->needs(replay);
    app.add_flag("--wait-client", o.wait_client,
                 "Start the replay at the first ?WATCH; exit once it is served [replay.wait_client]")
        ->needs(replay);
    app.add_option("--record", o.record_dir, "Record raw device input into this folder [record.dir]");
    app.add_option("--nmea-tty", o.nmea_tty, "Add an NMEA receiver on PATH[:BAUD] (a [[source]] of driver nmea-tty)");
    app.add_option("--gpsd", o.gpsd,
                   "Read a running gpsd at HOST[:PORT] (default port 2947; a [[source]] of driver gpsd)");
    app.add_option("--log-level", o.log_level, "trace, debug, info, warn, error, critical, off [daemon.log_level]")
        ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error", "critical", "off"}));
    app.add_option("--ap-map", o.ap_map,
                   "AP map SQLite file; \"\" for none (default /var/lib/seampos/apmap.sqlite) [daemon.ap_map]");
    app.add_flag("--foreground", o.foreground, "Stay in the foreground (seamposd always does; systemd supervises it)");
    app.add_flag("--version", version, "Print the version and exit");
}

drivers::DriverSpec tty_spec(const std::string& arg) {
    drivers::DriverSpec spec;
    spec.driver = "nmea-tty";
    const std::size_t colon = arg.rfind(':');
    if (colon != std::string::npos && colon + 1 < arg.size() &&
        arg.find_first_not_of("0123456789", colon + 1) == std::string::npos) {
        spec.options["path"] = arg.substr(0, colon);
        spec.options["baud"] = arg.substr(colon + 1);
    } else {
        spec.options["path"] = arg;
    }
    return spec;
}

void add_shortcut_source(Config& c, drivers::DriverSpec spec) {
    SourceConfig sc;
    sc.spec = std::move(spec);
    c.sources.push_back(std::move(sc));
    assign_default_devices(c.sources);  // names it gnssN after the receivers before it
}

}  // namespace

drivers::DriverSpec gpsd_spec(const std::string& arg) {
    drivers::DriverSpec spec;
    spec.driver = "gpsd";
    std::string host = arg;
    std::string port;
    if (!arg.empty() && arg.front() == '[') {
        const std::size_t close = arg.find(']');
        if (close == std::string::npos) throw ConfigError("", 0, "--gpsd", "unclosed '[' in \"" + arg + "\"");
        host = arg.substr(1, close - 1);
        if (close + 1 < arg.size()) {
            if (arg[close + 1] != ':') throw ConfigError("", 0, "--gpsd", "expected ':' after ']' in \"" + arg + "\"");
            port = arg.substr(close + 2);
        }
    } else if (const std::size_t colon = arg.find(':'); colon != std::string::npos) {
        if (arg.find(':', colon + 1) != std::string::npos) {
            throw ConfigError("", 0, "--gpsd", "write an IPv6 address as [ADDR]:PORT, not \"" + arg + "\"");
        }
        host = arg.substr(0, colon);
        port = arg.substr(colon + 1);
    }
    if (host.empty()) throw ConfigError("", 0, "--gpsd", "no host in \"" + arg + "\" (expected HOST[:PORT])");
    spec.options["host"] = host;
    if (!port.empty() || arg.find(':') != std::string::npos) {
        const bool digits = !port.empty() && port.size() <= 5 &&
                            port.find_first_not_of("0123456789") == std::string::npos;
        if (!digits || std::stoi(port) < 1 || std::stoi(port) > 65535) {
            throw ConfigError("", 0, "--gpsd", "port \"" + port + "\" is not in 1-65535");
        }
        spec.options["port"] = port;
    }
    return spec;
}

std::variant<CliOptions, int> parse_cli(int argc, const char* const* argv) {
    CLI::App app{"seamposd: seamless positioning daemon (gpsd JSON protocol)", "seamposd"};
    CliOptions o;
    bool version = false;
    add_options(app, o, version);
    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        return app.exit(e);
    }
    if (version) {
        std::cout << "seamposd " << protocol::kRelease << " (rev " << SEAMPOS_REV << ")\n";
        return 0;
    }
    return o;
}

void apply_cli(Config& c, const CliOptions& o) {
    if (o.socket) c.daemon.socket = *o.socket;
    if (o.tcp) c.daemon.tcp = *o.tcp;
    if (o.log_level) c.daemon.log_level = *o.log_level;
    if (o.ap_map) {
        c.daemon.ap_map = *o.ap_map;
        c.daemon.ap_map_given = true;
    }
    if (o.replay_dir) {
        c.replay.dir = *o.replay_dir;
        // A replay on the command line replaces the configured hardware.
        c.sources.clear();
    }
    if (o.rate) {
        c.replay.rate = *o.rate;
        c.replay.fast = false;
    }
    if (o.fast) c.replay.fast = true;
    if (o.wait_client) c.replay.wait_client = true;
    if (o.record_dir) c.record.dir = *o.record_dir;
    if (o.nmea_tty) add_shortcut_source(c, tty_spec(*o.nmea_tty));
    if (o.gpsd) add_shortcut_source(c, gpsd_spec(*o.gpsd));
}

Config build_config(const CliOptions& o) {
    Config c;
    if (o.config_file) {
        c = load_config(*o.config_file);
    } else if (std::error_code ec; std::filesystem::exists(kDefaultConfigFile, ec)) {
        c = load_config(kDefaultConfigFile);
    }
    apply_cli(c, o);
    validate(c);
    // At start-up and on every SIGHUP, so a file still using old key names is
    // noticed before the release that stops reading them.
    for (const ConfigWarning& w : c.warnings) spdlog::warn("{}", w.message());
    return c;
}

}  // namespace seampos::daemon
