// [[source]] tables: one per device, checked against the driver registry, and
// the device ids they get by default.
#include <algorithm>
#include <sstream>

#include "daemon/config/table_reader.hpp"

namespace seampos::daemon {
namespace config_detail {
namespace {

std::string option_text(const toml::node& n) {
    if (n.is_string()) return n.as_string()->get();
    if (n.is_integer()) return std::to_string(n.as_integer()->get());
    if (n.is_boolean()) return n.as_boolean()->get() ? "true" : "false";
    std::ostringstream s;
    s << n.value<double>().value_or(0.0);
    return s.str();
}

SourceConfig read_source(const toml::table& t, std::size_t index, ReadContext& context) {
    const std::string path = "source[" + std::to_string(index) + "]";
    TableReader r(t, path, context);
    SourceConfig sc;
    sc.line = line_of(t);
    const toml::node* driver = r.take("driver");
    if (driver == nullptr || !driver->is_string()) {
        throw ConfigError(context.file, sc.line, path + ".driver", "every [[source]] needs driver = \"NAME\"");
    }
    sc.spec.driver = driver->as_string()->get();
    const drivers::DriverEntry* entry = drivers::find_driver(sc.spec.driver);
    if (entry == nullptr) r.fail(*driver, "driver", "unknown driver '" + sc.spec.driver + "'");
    r.str("device", sc.spec.device);
    if (const auto* d = t.get("device"); d != nullptr && sc.spec.device.empty()) {
        r.fail(*d, "device", "must not be empty");
    }
    sc.device_given = !sc.spec.device.empty();
    for (auto&& [k, v] : t) {
        const std::string key(k.str());
        if (key == "driver" || key == "device") continue;
        const auto& keys = entry->option_keys;
        if (std::find(keys.begin(), keys.end(), key) == keys.end()) {
            r.fail(v, key, "not an option of driver '" + sc.spec.driver + "'");
        }
        if (!v.is_value()) r.fail(v, key, "expected a string, number or boolean");
        sc.spec.options[key] = option_text(v);
        sc.key_lines[key] = line_of(v);
    }
    return sc;
}

}  // namespace

void read_sources(const toml::node& n, std::vector<SourceConfig>& out, const std::string& file) {
    const toml::array* arr = n.as_array();
    if (arr == nullptr || !arr->is_array_of_tables()) {
        throw ConfigError(file, line_of(n), "source", "expected [[source]] tables");
    }
    ReadContext context{file, nullptr, {}};
    for (std::size_t i = 0; i < arr->size(); ++i) {
        out.push_back(read_source(*arr->get(i)->as_table(), i, context));
    }
    assign_default_devices(out);
    check_device_ids(out, file);
}

}  // namespace config_detail

bool is_pps_driver(std::string_view driver) { return driver.rfind("pps-", 0) == 0; }

// Receivers are gnss0, gnss1, ... in order; a PPS source belongs to a receiver,
// so by default it names the first one, which is how its edges meet that
// receiver's NMEA times in the same clock mapper.
void assign_default_devices(std::vector<SourceConfig>& sources) {
    std::size_t receivers = 0;
    std::string first_receiver;
    for (auto& sc : sources) {
        if (is_pps_driver(sc.spec.driver)) continue;
        if (!sc.device_given) sc.spec.device = "gnss" + std::to_string(receivers);
        if (first_receiver.empty()) first_receiver = sc.spec.device;
        ++receivers;
    }
    for (auto& sc : sources) {
        if (is_pps_driver(sc.spec.driver) && !sc.device_given) {
            sc.spec.device = first_receiver.empty() ? "gnss0" : first_receiver;
        }
    }
}

void check_device_ids(const std::vector<SourceConfig>& sources, const std::string& file) {
    for (std::size_t i = 0; i < sources.size(); ++i) {
        for (std::size_t j = 0; j < i; ++j) {
            const auto& a = sources[i];
            const auto& b = sources[j];
            if (a.spec.device != b.spec.device ||
                is_pps_driver(a.spec.driver) != is_pps_driver(b.spec.driver)) {
                continue;
            }
            const std::string where = b.line > 0 ? " at line " + std::to_string(b.line) : std::string(" (command line)");
            throw ConfigError(a.line > 0 ? file : std::string(), a.line, "source[" + std::to_string(i) + "].device",
                              "device \"" + a.spec.device + "\" is already used by the " + b.spec.driver +
                                  " source" + where +
                                  (is_pps_driver(a.spec.driver) ? " (a device has at most one PPS source)"
                                                                : " (only a PPS source may share a receiver's device id)"));
        }
    }
}

}  // namespace seampos::daemon
