// `seampos`: the command-line client of seamposd and the recording tools.
#include <chrono>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <sstream>

#include "tools/cli11.hpp"

#include "drivers/replay/recording.hpp"
#include "tools/client.hpp"
#include "tools/eval/eval_command.hpp"
#include "tools/import_nmea.hpp"
#include "tools/plot/plot_command.hpp"
#include "tools/sim/sim_command.hpp"

namespace {

using seampos::tools::ClientError;
using seampos::tools::Connection;
using seampos::tools::Endpoint;

struct ConnectArgs {
    std::string socket = std::string(seampos::tools::kDefaultSocket);
    std::string tcp;
    Endpoint endpoint() const {
        if (!tcp.empty()) return seampos::tools::parse_tcp_endpoint(tcp);
        Endpoint e;
        e.socket_path = socket;
        return e;
    }
};

void add_connect_options(CLI::App& cmd, ConnectArgs& args) {
    cmd.add_option("--socket", args.socket, "seamposd's Unix socket")->capture_default_str();
    cmd.add_option("--tcp", args.tcp, "connect over TCP instead, HOST:PORT");
}

std::chrono::milliseconds ms(double seconds) {
    return std::chrono::milliseconds(static_cast<long long>(seconds * 1000.0));
}

int run_watch(const ConnectArgs& args, bool json, long long count, double timeout_s) {
    Connection c(args.endpoint());
    c.send(seampos::tools::kWatchCommand);
    long long seen = 0;
    // Without --timeout, wait for fixes as long as the daemon runs.
    const auto wait = timeout_s > 0 ? ms(timeout_s) : std::chrono::hours(24 * 365);
    while (count <= 0 || seen < count) {
        std::optional<nlohmann::json> tpv;
        try {
            tpv = c.wait_for("TPV", wait);
        } catch (const seampos::tools::ConnectionClosed& e) {
            // Without --count, the daemon ending the stream (a finished replay) is the end.
            std::fprintf(stderr, "seampos watch: %s after %lld fixes\n", e.what(), seen);
            return count <= 0 ? 0 : 1;
        }
        if (!tpv) {
            std::fprintf(stderr, "seampos watch: no TPV within %.1f s\n", timeout_s);
            return 1;
        }
        ++seen;
        std::cout << (json ? tpv->dump() : seampos::tools::format_tpv(*tpv)) << std::endl;
    }
    return 0;
}

int run_status(const ConnectArgs& args, bool json, double timeout_s) {
    Connection c(args.endpoint());
    c.send("?DEVICES;");
    auto devices = c.wait_for("DEVICES", ms(timeout_s));
    if (!devices) throw ClientError("no DEVICES reply within the timeout");
    c.send("?STATUS;");
    nlohmann::json status;  // stays null against a daemon without ?STATUS (plain gpsd)
    const auto deadline = std::chrono::steady_clock::now() + ms(timeout_s);
    while (std::chrono::steady_clock::now() < deadline) {
        auto reply = c.read_object(std::chrono::duration_cast<std::chrono::milliseconds>(
            deadline - std::chrono::steady_clock::now()));
        if (!reply) break;
        const std::string cls = reply->value("class", "");
        if (cls == "STATUS") status = *reply;
        if (cls == "STATUS" || cls == "ERROR") break;
    }
    if (json) {
        std::cout << devices->dump() << "\n";
        if (!status.is_null()) std::cout << status.dump() << "\n";
    } else {
        std::cout << seampos::tools::format_status(*devices, status);
    }
    return 0;
}

int run_import(const std::string& log_path, const std::string& out, const std::string& device) {
    std::ifstream in(log_path, std::ios::binary);
    if (!in) throw ClientError(log_path + ": cannot open");
    std::ostringstream text;
    text << in.rdbuf();
    seampos::tools::ImportOptions options;
    options.device = device;
    const auto log = seampos::tools::import_nmea_log(text.str(), options);
    seampos::tools::write_imported(log, options, out);
    std::printf("%s: %zu records for device %s (%llu comment lines dropped)%s\n", out.c_str(),
                log.records.size(), device.c_str(), static_cast<unsigned long long>(log.comment_lines),
                log.initial_date ? ", initial date from # Date:" : "");
    return 0;
}

}  // namespace

int main(int argc, char** argv) {
    CLI::App app{"seampos: client of seamposd and recording tools"};
    app.require_subcommand(1);

    ConnectArgs watch_args;
    bool watch_json = false;
    long long watch_count = 0;
    double watch_timeout_s = 0;
    auto* watch = app.add_subcommand("watch", "print fixes as they come (one line per TPV)");
    add_connect_options(*watch, watch_args);
    watch->add_flag("--json", watch_json, "print each TPV as the raw JSON line");
    watch->add_option("--count", watch_count, "exit after N fixes (0: run until interrupted)");
    watch->add_option("--timeout", watch_timeout_s, "fail if no fix comes within S seconds");

    ConnectArgs get_args;
    bool get_json = false;
    double get_timeout_s = 10;
    auto* get = app.add_subcommand("get", "print one fix and exit");
    add_connect_options(*get, get_args);
    get->add_flag("--json", get_json, "print the TPV as JSON");
    get->add_option("--timeout", get_timeout_s, "seconds to wait for a fix")->capture_default_str();

    ConnectArgs status_args;
    bool status_json = false;
    double status_timeout_s = 5;
    auto* status = app.add_subcommand("status", "devices, sources and counters of the daemon");
    add_connect_options(*status, status_args);
    status->add_flag("--json", status_json, "print the DEVICES and STATUS replies as JSON");
    status->add_option("--timeout", status_timeout_s, "seconds to wait for replies")->capture_default_str();

    std::string import_log;
    std::string import_out;
    std::string import_device = "dev0";
    auto* import = app.add_subcommand("import-nmea", "turn a plain NMEA log into a recording folder");
    import->add_option("LOG", import_log, "NMEA log (gpsd regression-log style)")->required();
    import->add_option("OUT", import_out, "recording folder to create")->required();
    import->add_option("--device", import_device, "device id in the recording")->capture_default_str();

    const seampos::tools::Subcommand more[] = {
        seampos::tools::add_sim_command(app),
        seampos::tools::add_eval_command(app),
        seampos::tools::add_plot_command(app),
    };

    CLI11_PARSE(app, argc, argv);
    try {
        for (const auto& command : more) {
            if (*command.app) return command.run();
        }
        if (*watch) return run_watch(watch_args, watch_json, watch_count, watch_timeout_s);
        if (*get) return run_watch(get_args, get_json, 1, get_timeout_s);
        if (*status) return run_status(status_args, status_json, status_timeout_s);
        if (*import) return run_import(import_log, import_out, import_device);
    } catch (const std::exception& e) {
        std::fprintf(stderr, "seampos: %s\n", e.what());
        return 1;
    }
    return 2;
}
