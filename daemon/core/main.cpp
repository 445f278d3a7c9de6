// seamposd entry point: command line, logging, then the daemon's loop.
#include <spdlog/sinks/stdout_sinks.h>
#include <spdlog/spdlog.h>

#include <cstdlib>
#include <exception>
#include <iostream>

#include "daemon/core/cli.hpp"
#include "daemon/core/daemon.hpp"
#include "daemon/core/notify.hpp"

namespace {

// stderr only: under systemd the journal collects it and stamps the time itself.
void setup_logging(const std::string& level) {
    auto logger = spdlog::stderr_logger_mt("seamposd");
    if (std::getenv("JOURNAL_STREAM") != nullptr) {
        logger->set_pattern("<%l> %v");
    } else {
        logger->set_pattern("%Y-%m-%d %H:%M:%S.%e seamposd[%P] %l: %v");
    }
    spdlog::set_default_logger(logger);
    spdlog::set_level(spdlog::level::from_str(level));
    spdlog::flush_on(spdlog::level::info);
}

}  // namespace

int main(int argc, char** argv) {
    using namespace seampos::daemon;
    const auto parsed = parse_cli(argc, argv);
    if (const int* status = std::get_if<int>(&parsed)) return *status;
    const CliOptions& options = std::get<CliOptions>(parsed);
    try {
        Config config = build_config(options);
        setup_logging(config.daemon.log_level);
        Daemon daemon(std::move(config), [options] { return build_config(options); });
        return daemon.run();
    } catch (const std::exception& e) {
        if (spdlog::default_logger() != nullptr) spdlog::critical("{}", e.what());
        std::cerr << "seamposd: " << e.what() << "\n";
        notify::status(std::string("failed: ") + e.what());
        return 1;
    }
}
