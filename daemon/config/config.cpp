// TOML config loader. Strict: an unknown key or a value of the wrong type is
// an error naming file:line and the dotted key, because a silently ignored
// typo in a positioning daemon's config shows up much later as a wrong fix.
#include "daemon/config/config.hpp"
#include "daemon/apmap/ap_map.hpp"

#include <toml++/toml.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <fstream>
#include <optional>
#include <sstream>

namespace seampos::daemon {
namespace {

std::string message(const std::string& file, std::uint32_t line, const std::string& key,
                    const std::string& why) {
    std::string m = file.empty() ? std::string("config") : file;
    if (line > 0) m += ":" + std::to_string(line);
    if (!key.empty()) m += ": key '" + key + "'";
    return m + ": " + why;
}

// Walks one TOML table: each getter consumes a key; finish() rejects the rest.
class TableReader {
public:
    TableReader(const toml::table& t, std::string path, const std::string& file)
        : table_(t), path_(std::move(path)), file_(file) {}

    [[noreturn]] void fail(const toml::node& n, std::string_view key, const std::string& why) const {
        throw ConfigError(file_, static_cast<std::uint32_t>(n.source().begin.line), dotted(key), why);
    }
    std::string dotted(std::string_view key) const {
        return path_.empty() ? std::string(key) : path_ + "." + std::string(key);
    }

    const toml::node* take(std::string_view key) {
        const toml::node* n = table_.get(key);
        if (n != nullptr) used_.emplace_back(key);
        return n;
    }

    void str(std::string_view key, std::string& out) {
        if (const auto* n = take(key)) {
            if (!n->is_string()) fail(*n, key, "expected a string");
            out = n->as_string()->get();
        }
    }
    void boolean(std::string_view key, bool& out) {
        if (const auto* n = take(key)) {
            if (!n->is_boolean()) fail(*n, key, "expected true or false");
            out = n->as_boolean()->get();
        }
    }
    void number(std::string_view key, double& out, double min, double max) {
        if (const auto* n = take(key)) {
            if (!n->is_number()) fail(*n, key, "expected a number");
            const double v = n->value<double>().value_or(0.0);
            if (!std::isfinite(v) || v < min || v > max) {
                fail(*n, key, "out of range [" + fmt(min) + ", " + fmt(max) + "]");
            }
            out = v;
        }
    }
    template <class Int>
    void integer(std::string_view key, Int& out, std::int64_t min, std::int64_t max) {
        if (const auto* n = take(key)) {
            if (!n->is_integer()) fail(*n, key, "expected an integer");
            const std::int64_t v = n->as_integer()->get();
            if (v < min || v > max) {
                fail(*n, key, "out of range [" + std::to_string(min) + ", " + std::to_string(max) + "]");
            }
            out = static_cast<Int>(v);
        }
    }
    const toml::table* subtable(std::string_view key) {
        const auto* n = take(key);
        if (n == nullptr) return nullptr;
        if (!n->is_table()) fail(*n, key, "expected a table");
        return n->as_table();
    }
    void finish() const {
        for (auto&& [k, v] : table_) {
            if (std::find(used_.begin(), used_.end(), k.str()) == used_.end()) {
                fail(v, k.str(), "unknown key");
            }
        }
    }
    const toml::table& table() const { return table_; }

private:
    static std::string fmt(double v) {
        std::ostringstream s;
        s << v;
        return s.str();
    }
    const toml::table& table_;
    std::string path_;
    const std::string& file_;
    std::vector<std::string> used_;
};

void read_daemon(TableReader r, DaemonSettings& d) {
    r.str("socket", d.socket);
    r.str("socket_group", d.socket_group);
    if (const auto* n = r.take("socket_mode")) {
        // TOML has octal integers (0o660); a string "0660" is accepted too.
        std::int64_t mode = -1;
        if (n->is_integer()) {
            mode = n->as_integer()->get();
        } else if (n->is_string()) {
            const std::string& s = n->as_string()->get();
            if (!s.empty() && s.find_first_not_of("01234567") == std::string::npos && s.size() <= 4) {
                mode = std::stoll(s, nullptr, 8);
            }
        }
        if (mode < 0 || mode > 0777) r.fail(*n, "socket_mode", "expected an octal mode such as 0o660");
        d.socket_mode = static_cast<std::uint32_t>(mode);
    }
    r.str("tcp", d.tcp);
    r.boolean("tcp_allow_remote", d.tcp_allow_remote);
    r.str("log_level", d.log_level);
    if (const auto* n = r.table().get("log_level"); n != nullptr && !is_log_level(d.log_level)) {
        r.fail(*n, "log_level", "expected one of trace, debug, info, warn, error, critical, off");
    }
    r.number("client_stall_timeout_s", d.client_stall_timeout_s, 0.1, 3600.0);
    r.integer("client_queue_max_bytes", d.client_queue_max_bytes, 4096, std::int64_t{1} << 32);
    r.integer("client_high_water_bytes", d.client_high_water_bytes, 1024, std::int64_t{1} << 32);
    r.integer("max_clients", d.max_clients, 1, 4096);
    r.integer("max_bad_requests", d.max_bad_requests, 1, 1000);
    if (r.table().get("ap_map") != nullptr) d.ap_map_given = true;
    r.str("ap_map", d.ap_map);
    r.finish();
}

// A string key whose value must be one of `names`; returns the index.
template <std::size_t N>
std::optional<std::size_t> choice(TableReader& r, std::string_view key,
                                  const std::array<std::string_view, N>& names) {
    const toml::node* n = r.take(key);
    if (n == nullptr) return std::nullopt;
    const std::string v = n->is_string() ? n->as_string()->get() : std::string();
    for (std::size_t i = 0; i < N; ++i) {
        if (names[i] == v) return i;
    }
    std::string list;
    for (const auto& name : names) list += (list.empty() ? "\"" : ", \"") + std::string(name) + "\"";
    r.fail(*n, key, "expected one of " + list);
}

// [engine.wifi] keys for APs whose clocks are disciplined to UTC.
void read_synced_aps(TableReader& r, engine::SyncedApClocks& s) {
    r.number("synced_ap_sigma_ns", s.offset_sigma_ns, 0.0, 1e6);
    r.number("synced_ap_rate_sigma_ppb", s.rate_sigma_ppb, 1e-6, 1e6);
    r.number("synced_ap_correlation_s", s.correlation_s, 0.0, 86400.0);
    r.boolean("synced_ap_shared_reference", s.shared_reference);
    r.number("synced_ap_reference_sigma_ns", s.reference_sigma_ns, 0.0, 1e6);
    r.number("synced_ap_copy_interval_s", s.copy_interval_s, 0.0, 86400.0);
    const toml::node* n = r.take("synced_aps");
    if (n == nullptr) return;
    const toml::array* list = n->as_array();
    if (list == nullptr) r.fail(*n, "synced_aps", "expected an array of BSSIDs (\"aa:bb:cc:dd:ee:ff\")");
    s.bssids.clear();
    for (const toml::node& item : *list) {
        const auto bssid = item.is_string() ? hal::MacAddress::parse(item.as_string()->get()) : std::nullopt;
        if (!bssid) r.fail(item, "synced_aps", "expected a BSSID such as \"aa:bb:cc:dd:ee:ff\"");
        s.bssids.push_back(*bssid);
    }
}

// [engine.wifi]: the WiFi chain (engine/wifi/chain.hpp). thesis_test is read
// first, so the keys written beside it refine the preset instead of being
// overwritten by it whatever their order in the file.
void read_wifi(TableReader r, engine::WifiChainConfig& w) {
    if (const auto* n = r.take("thesis_test")) {
        if (!n->is_integer() || n->as_integer()->get() < 1 || n->as_integer()->get() > 4) {
            r.fail(*n, "thesis_test", "expected a Table 4-1 test number 1-4");
        }
        w = engine::waploc_thesis_test(static_cast<int>(n->as_integer()->get()), w);
    }
    r.boolean("enabled", w.enabled);
    constexpr std::array<std::string_view, 4> kClocks{"auto", "utc", "monotonic", "ignore"};
    constexpr std::array<engine::RxTimestampClock, 4> kClockValues{
        engine::RxTimestampClock::Auto, engine::RxTimestampClock::Utc,
        engine::RxTimestampClock::Monotonic, engine::RxTimestampClock::Ignore};
    if (const auto i = choice(r, "rx_clock", kClocks)) w.rx_clock = kClockValues.at(*i);
    r.number("kernel_rx_sigma_ns", w.kernel_rx_sigma_ns, 1.0, 1e9);
    r.number("max_locating_sigma_ns", w.max_locating_sigma_ns, 0.01, 1e9);
    r.number("max_reference_sigma_m", w.max_reference_sigma_m, 0.01, 1e4);
    r.number("max_fix_gap_s", w.max_fix_gap_s, 0.01, 3600.0);
    r.number("max_ap_sigma_m", w.max_ap_sigma_m, 0.01, 1e4);
    r.number("max_located_sigma_m", w.max_located_sigma_m, 0.01, 1e6);
    r.number("min_rival_cost_gap", w.min_rival_cost_gap, 0.0, 1e6);
    r.number("min_located_cross_spread_m", w.min_located_cross_spread_m, 0.0, 1e4);
    r.boolean("ftm", w.ftm.enabled);
    r.integer("min_position_aps", w.min_position_aps, 3, 64);
    r.number("position_interval_s", w.position_interval_s, 0.01, 3600.0);
    r.number("position_window_s", w.position_window_s, 0.01, 3600.0);
    r.number("gnss_fresh_s", w.gnss_fresh_s, 0.0, 3600.0);
    r.boolean("share_observations", w.share_observations);
    r.integer("max_references", w.locator.max_references, 3, engine::kMaxApReferences);
    constexpr std::array<std::string_view, 2> kPolicies{"keep-first", "replace-by-hdop"};
    if (const auto i = choice(r, "policy", kPolicies)) {
        w.locator.policy = *i == 0 ? engine::ReferencePolicy::KeepFirst : engine::ReferencePolicy::ReplaceByHdop;
    }
    r.number("clock_window_s", w.locator.clock_window_s, 0.0, 86400.0);
    r.boolean("carry_clock", w.locator.carry_clock);
    r.number("fix_error_correlation_s", w.locator.fix_error_correlation_s, 0.0, 86400.0);
    w.ftm.locator.fix_error_correlation_s = w.locator.fix_error_correlation_s;  // one GNSS receiver, one τ
    r.number("resync_interval_s", w.sync.resync_interval_s, 0.0, 86400.0);
    constexpr std::array<std::string_view, 3> kLosses{"none", "huber", "cauchy"};
    constexpr std::array<engine::RobustLoss, 3> kLossValues{engine::RobustLoss::None, engine::RobustLoss::Huber,
                                                            engine::RobustLoss::Cauchy};
    if (const auto i = choice(r, "loss", kLosses)) w.locator.loss = kLossValues.at(*i);
    read_synced_aps(r, w.synced_aps);
    r.finish();
}

void read_engine(TableReader r, engine::EngineConfig& e, const std::string& file) {
    if (const auto* origin = r.subtable("origin")) {
        TableReader o(*origin, r.dotted("origin"), file);
        engine::Geodetic g;
        for (const char* k : {"lat_deg", "lon_deg", "h_m"}) {
            if (origin->get(k) == nullptr) r.fail(*origin, "origin", std::string("missing '") + k + "'");
        }
        o.number("lat_deg", g.lat_deg, -90.0, 90.0);
        o.number("lon_deg", g.lon_deg, -180.0, 180.0);
        o.number("h_m", g.h_m, -12000.0, 100000.0);
        o.finish();
        e.origin = g;
    }
    if (const auto* gnss = r.subtable("gnss")) {
        TableReader g(*gnss, r.dotted("gnss"), file);
        g.number("uere_m", e.gnss.uere_m, 0.01, 1000.0);
        g.number("uere_dgps_m", e.gnss.uere_dgps_m, 0.01, 1000.0);
        g.number("default_hdop", e.gnss.default_hdop, 0.1, 100.0);
        g.number("vdop_over_hdop", e.gnss.vdop_over_hdop, 0.1, 20.0);
        g.finish();
    }
    if (const auto* wifi = r.subtable("wifi")) read_wifi(TableReader(*wifi, r.dotted("wifi"), file), e.wifi);
    r.finish();
}

// [time]: the clock mapper's settings a user knows about their receiver
// (docs/configuration.md). Latencies are in ms because that is how receivers
// document them; the mapper keeps ns.
void read_time(TableReader r, engine::ClockMapperConfig& t) {
    if (const auto* n = r.take("labelling")) {
        const std::string v = n->is_string() ? n->as_string()->get() : std::string();
        if (v == "nmea_after_edge") {
            t.labelling = engine::PpsLabelling::NmeaNamesPrecedingEdge;
        } else if (v == "nmea_before_edge") {
            t.labelling = engine::PpsLabelling::NmeaNamesFollowingEdge;
        } else {
            r.fail(*n, "labelling", "expected \"nmea_after_edge\" or \"nmea_before_edge\"");
        }
    }
    r.number("pps_sigma_ns", t.pps_sigma_ns, 0.1, 1e8);
    double mean_ms = static_cast<double>(t.nmea_latency_mean_ns) * 1e-6;
    r.number("nmea_latency_mean_ms", mean_ms, -1000.0, 1000.0);
    t.nmea_latency_mean_ns = std::llround(mean_ms * 1e6);
    double bias_ms = t.nmea_latency_bias_sigma_ns * 1e-6;
    r.number("nmea_latency_bias_sigma_ms", bias_ms, 0.0, 1000.0);
    t.nmea_latency_bias_sigma_ns = bias_ms * 1e6;
    double jitter_ms = t.nmea_latency_jitter_sigma_ns * 1e-6;
    r.number("nmea_latency_jitter_sigma_ms", jitter_ms, 0.01, 1000.0);
    t.nmea_latency_jitter_sigma_ns = jitter_ms * 1e6;
    double gate_sigma = std::sqrt(t.gate_chi2);
    r.number("gate_sigma", gate_sigma, 2.0, 100.0);
    t.gate_chi2 = gate_sigma * gate_sigma;
    r.number("oscillator_h0", t.noise.h0, 1e-30, 1e-10);
    r.number("oscillator_h_m2", t.noise.h_m2, 1e-35, 1e-10);
    r.finish();
}

std::string option_text(const toml::node& n) {
    if (n.is_string()) return n.as_string()->get();
    if (n.is_integer()) return std::to_string(n.as_integer()->get());
    if (n.is_boolean()) return n.as_boolean()->get() ? "true" : "false";
    std::ostringstream s;
    s << n.value<double>().value_or(0.0);
    return s.str();
}

SourceConfig read_source(const toml::table& t, std::size_t index, const std::string& file) {
    const std::string path = "source[" + std::to_string(index) + "]";
    TableReader r(t, path, file);
    SourceConfig sc;
    sc.line = static_cast<std::uint32_t>(t.source().begin.line);
    const toml::node* driver = r.take("driver");
    if (driver == nullptr || !driver->is_string()) {
        throw ConfigError(file, sc.line, path + ".driver", "every [[source]] needs driver = \"NAME\"");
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
        sc.key_lines[key] = static_cast<std::uint32_t>(v.source().begin.line);
    }
    return sc;
}

void read_sources(const toml::node& n, std::vector<SourceConfig>& out, const std::string& file) {
    const toml::array* arr = n.as_array();
    if (arr == nullptr || !arr->is_array_of_tables()) {
        throw ConfigError(file, static_cast<std::uint32_t>(n.source().begin.line), "source",
                          "expected [[source]] tables");
    }
    for (std::size_t i = 0; i < arr->size(); ++i) {
        out.push_back(read_source(*arr->get(i)->as_table(), i, file));
    }
    assign_default_devices(out);
    check_device_ids(out, file);
}

void read_replay(TableReader r, ReplaySettings& s) {
    r.str("dir", s.dir);
    r.number("rate", s.rate, 0.001, 1000.0);
    r.boolean("fast", s.fast);
    r.boolean("wait_client", s.wait_client);
    r.str("device", s.device);
    r.finish();
}

void read_record(TableReader r, RecordSettings& s) {
    r.str("dir", s.dir);
    r.number("flush_interval_s", s.flush_interval_s, 0.05, 3600.0);
    r.finish();
}

}  // namespace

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

ConfigError::ConfigError(std::string file_, std::uint32_t line_, std::string key_,
                         const std::string& why)
    : std::runtime_error(message(file_, line_, key_, why)),
      file(std::move(file_)),
      line(line_),
      key(std::move(key_)) {}

bool is_log_level(std::string_view level) {
    constexpr std::array<std::string_view, 7> kLevels{"trace", "debug", "info", "warn",
                                                      "error", "critical", "off"};
    return std::find(kLevels.begin(), kLevels.end(), level) != kLevels.end();
}

Config parse_config(std::string_view text, const std::string& file) {
    toml::table root;
    try {
        root = toml::parse(text, file);
    } catch (const toml::parse_error& e) {
        throw ConfigError(file, static_cast<std::uint32_t>(e.source().begin.line), "",
                          std::string(e.description()));
    }
    Config c;
    c.file = file;
    TableReader top(root, "", file);
    if (const auto* t = top.subtable("daemon")) read_daemon(TableReader(*t, "daemon", file), c.daemon);
    if (const auto* t = top.subtable("engine")) read_engine(TableReader(*t, "engine", file), c.engine, file);
    if (const auto* n = top.take("source")) read_sources(*n, c.sources, file);
    if (const auto* t = top.subtable("time")) read_time(TableReader(*t, "time", file), c.engine.time);
    if (const auto* t = top.subtable("replay")) read_replay(TableReader(*t, "replay", file), c.replay);
    if (const auto* t = top.subtable("record")) read_record(TableReader(*t, "record", file), c.record);
    top.finish();
    return c;
}

Config load_config(const std::filesystem::path& file) {
    std::ifstream in(file, std::ios::binary);
    if (!in) throw ConfigError(file.string(), 0, "", "cannot open the config file");
    std::ostringstream text;
    text << in.rdbuf();
    return parse_config(text.str(), file.string());
}

void validate(const Config& c) {
    const std::string file = c.file.string();
    if (!is_log_level(c.daemon.log_level)) {
        throw ConfigError(file, 0, "daemon.log_level", "unknown level '" + c.daemon.log_level + "'");
    }
    if (c.daemon.socket.empty()) throw ConfigError(file, 0, "daemon.socket", "must not be empty");
    if (c.daemon.client_high_water_bytes >= c.daemon.client_queue_max_bytes) {
        throw ConfigError(file, 0, "daemon.client_high_water_bytes",
                          "must be below daemon.client_queue_max_bytes");
    }
    if (!(c.replay.rate > 0.0) || !std::isfinite(c.replay.rate)) {
        throw ConfigError(file, 0, "replay.rate", "must be a positive number");
    }
    check_device_ids(c.sources, file);
    if (c.replay.wait_client && c.replay.dir.empty()) {
        throw ConfigError(file, 0, "replay.wait_client", "needs a replay (--replay DIR)");
    }
}

}  // namespace seampos::daemon
