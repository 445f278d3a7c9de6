// sd_notify wrapper; failures are only logged, since a notification lost to a
// missing service manager must never stop the daemon.
#include "daemon/core/notify.hpp"

#include <spdlog/spdlog.h>
#include <systemd/sd-daemon.h>

#include <string>

namespace seampos::daemon::notify {
namespace {

void send(const std::string& text) {
    const int rc = sd_notify(0, text.c_str());
    if (rc < 0) spdlog::debug("sd_notify({}) failed: {}", text, rc);
}

}  // namespace

void ready(std::string_view s) { send("READY=1\nSTATUS=" + std::string(s)); }
void status(std::string_view s) { send("STATUS=" + std::string(s)); }
void stopping() { send("STOPPING=1\nSTATUS=stopping"); }
void watchdog() { send("WATCHDOG=1"); }

std::optional<hal::Duration> watchdog_interval() {
    std::uint64_t usec = 0;
    if (sd_watchdog_enabled(0, &usec) <= 0 || usec == 0) return std::nullopt;
    return hal::Duration{static_cast<std::int64_t>(usec) * 1000 / 2};
}

}  // namespace seampos::daemon::notify
