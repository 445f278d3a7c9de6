#include "drivers/registry.hpp"

#include <array>

#include "drivers/gnss/gpsd_source.hpp"
#include "drivers/gnss/tty_source.hpp"
#include "drivers/pps/gpio_pps.hpp"
#include "drivers/pps/kernel_pps.hpp"
#include "drivers/wifi/ftm_source.hpp"
#include "drivers/wifi/monitor_source.hpp"

namespace seampos::drivers {

namespace {

std::string join_keys(std::span<const std::string_view> keys) {
    std::string out;
    for (auto k : keys) out += (out.empty() ? "" : ", ") + std::string(k);
    return out;
}

// Every option key must be one the driver declares; a typo must not pass silently.
void check_keys(const DriverSpec& spec, std::span<const std::string_view> keys) {
    for (const auto& [key, value] : spec.options) {
        bool known = false;
        for (auto k : keys) known = known || k == key;
        if (!known) {
            throw DriverOptionError(key, "driver " + spec.driver + ": unknown option \"" + key +
                                             "\" (accepted: " + join_keys(keys) + ")");
        }
    }
}

const std::array<DriverEntry, 6> kDrivers{{
    {"nmea-tty", "NMEA 0183 GNSS receiver on a serial or USB tty", gnss::kTtyOptionKeys,
     &gnss::make_tty_source},
    {"gpsd", "a running gpsd, through libgps (TPV, SKY, GST)", gnss::kGpsdOptionKeys,
     &gnss::make_gpsd_source},
    {"pps-kernel", "kernel PPS device (RFC 2783, /dev/ppsN)", pps::kKernelPpsOptionKeys,
     &pps::make_kernel_pps_source},
    {"pps-gpio", "PPS on a GPIO line (libgpiod rising-edge events)", pps::kGpioPpsOptionKeys,
     &pps::make_gpio_pps_source},
    {"wifi-monitor", "WiFi beacons from a monitor interface (nl80211, AF_PACKET)",
     wifi::kMonitorOptionKeys, &wifi::make_monitor_source},
    {"wifi-ftm", "802.11mc FTM ranges to configured APs (nl80211 peer measurement)", wifi::kFtmOptionKeys,
     &wifi::make_ftm_source},
}};

}  // namespace

std::span<const DriverEntry> driver_table() { return kDrivers; }

const DriverEntry* find_driver(std::string_view name) {
    for (const auto& d : kDrivers) {
        if (d.name == name) return &d;
    }
    return nullptr;
}

std::unique_ptr<hal::Source> make_source(const DriverSpec& spec, hal::MeasurementSink& sink,
                                         hal::RawTap* tap) {
    const DriverEntry* entry = find_driver(spec.driver);
    if (entry == nullptr) {
        std::string names;
        for (const auto& d : kDrivers) names += (names.empty() ? "" : ", ") + std::string(d.name);
        throw std::invalid_argument("unknown driver \"" + spec.driver + "\" (known: " + names + ")");
    }
    check_keys(spec, entry->option_keys);
    return entry->make(spec, sink, tap);
}

}  // namespace seampos::drivers
