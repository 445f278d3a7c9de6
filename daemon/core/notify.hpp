// systemd service notification (sd_notify). Every call is a no-op when the
// daemon does not run under systemd (NOTIFY_SOCKET unset).
#pragma once

#include <optional>
#include <string_view>

#include "hal/time.hpp"

namespace seampos::daemon::notify {

void ready(std::string_view status);
void status(std::string_view status);
void stopping();
void watchdog();
// Half of WATCHDOG_USEC when the service manager expects pings, else empty.
std::optional<hal::Duration> watchdog_interval();

}  // namespace seampos::daemon::notify
