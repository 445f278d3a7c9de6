// The one table of hardware drivers. The daemon builds sources only through it,
// so adding a driver is one file pair plus one row in registry.cpp.
#pragma once

#include <map>
#include <memory>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>

#include "hal/source.hpp"

namespace seampos::drivers {

// What the config file (a [[source]] table) or a command-line shortcut says.
struct DriverSpec {
    std::string driver;  // table key, e.g. "nmea-tty"
    std::string device;  // device id used in measurements and recordings, e.g. "gnss0"
    std::map<std::string, std::string> options;  // driver-specific, validated by the driver
};

// A driver rejects an option; the config loader maps `key` back to its file and line.
struct DriverOptionError : std::runtime_error {
    DriverOptionError(std::string key_, const std::string& what)
        : std::runtime_error(what), key(std::move(key_)) {}
    std::string key;
};

struct DriverEntry {
    std::string_view name;
    std::string_view description;
    std::span<const std::string_view> option_keys;  // every key the driver accepts
    std::unique_ptr<hal::Source> (*make)(const DriverSpec&, hal::MeasurementSink&, hal::RawTap*);
};

std::span<const DriverEntry> driver_table();
const DriverEntry* find_driver(std::string_view name);
// Throws DriverOptionError (bad option) or std::invalid_argument (unknown driver).
std::unique_ptr<hal::Source> make_source(const DriverSpec& spec, hal::MeasurementSink& sink,
                                         hal::RawTap* tap);

}  // namespace seampos::drivers
