// [engine.wifi]: the WiFi chain (engine::WifiChainConfig, engine/wifi/chain.hpp).
// Keys are the struct's field names, nested tables its nested structs:
// [engine.wifi.sync], [engine.wifi.locator], [engine.wifi.ftm],
// [engine.wifi.ftm.locator], [engine.wifi.synced_aps]. The flat keys of the
// previous release ([engine.wifi] policy, synced_ap_sigma_ns, ftm = true ...)
// are still read, each with a warning naming its new key.
#include <array>

#include "daemon/config/table_reader.hpp"
#include "hal/address.hpp"

namespace seampos::daemon::config_detail {
namespace {

// One field of a nested struct: its key, its key in the previous release's
// flat [engine.wifi] table (empty: none), and how to read it.
template <class T>
struct Field {
    std::string_view key;
    std::string_view old_key;
    void (*read)(const TableReader& r, const toml::node& n, std::string_view key, T& out);
};

const std::vector<std::string_view> kPolicies{"keep-first", "replace-by-hdop"};
const std::vector<std::string_view> kLosses{"none", "huber", "cauchy"};
constexpr std::array<engine::RobustLoss, 3> kLossValues{engine::RobustLoss::None, engine::RobustLoss::Huber,
                                                        engine::RobustLoss::Cauchy};

const std::array<Field<engine::ApLocatorConfig>, 6> kLocatorFields{{
    {"max_references", "max_references",
     [](const auto& r, const auto& n, auto k, auto& l) {
         l.max_references = static_cast<std::size_t>(r.integer_value(n, k, 3, engine::kMaxApReferences));
     }},
    {"policy", "policy",
     [](const auto& r, const auto& n, auto k, auto& l) {
         l.policy = r.choice_value(n, k, kPolicies) == 0 ? engine::ReferencePolicy::KeepFirst
                                                         : engine::ReferencePolicy::ReplaceByHdop;
     }},
    {"clock_window_s", "clock_window_s",
     [](const auto& r, const auto& n, auto k, auto& l) { r.number_value(n, k, l.clock_window_s, 0.0, 86400.0); }},
    {"carry_clock", "carry_clock",
     [](const auto& r, const auto& n, auto k, auto& l) { r.boolean_value(n, k, l.carry_clock); }},
    // Its old key set the FTM locator's τ too: read_wifi handles that one.
    {"fix_error_correlation_s", "",
     [](const auto& r, const auto& n, auto k, auto& l) {
         r.number_value(n, k, l.fix_error_correlation_s, 0.0, 86400.0);
     }},
    {"loss", "loss",
     [](const auto& r, const auto& n, auto k, auto& l) { l.loss = kLossValues.at(r.choice_value(n, k, kLosses)); }},
}};

const std::array<Field<engine::ApClockSyncConfig>, 1> kSyncFields{{
    {"resync_interval_s", "resync_interval_s",
     [](const auto& r, const auto& n, auto k, auto& s) { r.number_value(n, k, s.resync_interval_s, 0.0, 86400.0); }},
}};

const std::array<Field<engine::FtmLocatorConfig>, 1> kFtmLocatorFields{{
    {"fix_error_correlation_s", "",
     [](const auto& r, const auto& n, auto k, auto& l) {
         r.number_value(n, k, l.fix_error_correlation_s, 0.0, 86400.0);
     }},
}};

void read_bssids(const TableReader& r, const toml::node& n, std::string_view key, std::vector<hal::MacAddress>& out) {
    const toml::array* list = n.as_array();
    if (list == nullptr) r.fail(n, key, "expected an array of BSSIDs (\"aa:bb:cc:dd:ee:ff\")");
    out.clear();
    for (const toml::node& item : *list) {
        const auto bssid = item.is_string() ? hal::MacAddress::parse(item.as_string()->get()) : std::nullopt;
        if (!bssid) r.fail(item, key, "expected a BSSID such as \"aa:bb:cc:dd:ee:ff\"");
        out.push_back(*bssid);
    }
}

const std::array<Field<engine::SyncedApClocks>, 7> kSyncedApFields{{
    {"offset_sigma_ns", "synced_ap_sigma_ns",
     [](const auto& r, const auto& n, auto k, auto& s) { r.number_value(n, k, s.offset_sigma_ns, 0.0, 1e6); }},
    {"rate_sigma_ppb", "synced_ap_rate_sigma_ppb",
     [](const auto& r, const auto& n, auto k, auto& s) { r.number_value(n, k, s.rate_sigma_ppb, 1e-6, 1e6); }},
    {"correlation_s", "synced_ap_correlation_s",
     [](const auto& r, const auto& n, auto k, auto& s) { r.number_value(n, k, s.correlation_s, 0.0, 86400.0); }},
    {"shared_reference", "synced_ap_shared_reference",
     [](const auto& r, const auto& n, auto k, auto& s) { r.boolean_value(n, k, s.shared_reference); }},
    {"reference_sigma_ns", "synced_ap_reference_sigma_ns",
     [](const auto& r, const auto& n, auto k, auto& s) { r.number_value(n, k, s.reference_sigma_ns, 0.0, 1e6); }},
    {"copy_interval_s", "synced_ap_copy_interval_s",
     [](const auto& r, const auto& n, auto k, auto& s) { r.number_value(n, k, s.copy_interval_s, 0.0, 86400.0); }},
    {"bssids", "synced_aps",
     [](const auto& r, const auto& n, auto k, auto& s) { read_bssids(r, n, k, s.bssids); }},
}};

// A nested struct's table: every field under its own key, then no other key.
template <class T, std::size_t N>
void read_table(TableReader r, const std::array<Field<T>, N>& fields, T& out) {
    for (const auto& f : fields) {
        if (const auto* n = r.take(f.key)) f.read(r, *n, f.key, out);
    }
    r.finish();
}

// The same fields under their old flat keys in [engine.wifi] (`wifi`), for
// one release; `table` is the new table's dotted name.
template <class T, std::size_t N>
void read_old_keys(TableReader& wifi, const std::array<Field<T>, N>& fields, const std::string& table, T& out) {
    for (const auto& f : fields) {
        // A table is never an old flat value: it is the new form of the same name.
        if (const auto* n = wifi.table().get(f.old_key); f.old_key.empty() || (n != nullptr && n->is_table())) {
            continue;
        }
        const std::string new_key = table + "." + std::string(f.key);
        if (const auto* n = wifi.renamed(f.old_key, {new_key})) f.read(wifi, *n, f.old_key, out);
    }
}

// The chain's own fields, whose keys did not change.
void read_chain_fields(TableReader& r, engine::WifiChainConfig& w) {
    r.boolean("enabled", w.enabled);
    const std::vector<std::string_view> clocks{"auto", "utc", "monotonic", "ignore"};
    constexpr std::array<engine::RxTimestampClock, 4> kClockValues{
        engine::RxTimestampClock::Auto, engine::RxTimestampClock::Utc, engine::RxTimestampClock::Monotonic,
        engine::RxTimestampClock::Ignore};
    if (const auto* n = r.take("rx_clock")) w.rx_clock = kClockValues.at(r.choice_value(*n, "rx_clock", clocks));
    r.number("kernel_rx_sigma_ns", w.kernel_rx_sigma_ns, 1.0, 1e9);
    r.number("max_locating_sigma_ns", w.max_locating_sigma_ns, 0.01, 1e9);
    r.number("max_reference_sigma_m", w.max_reference_sigma_m, 0.01, 1e4);
    r.number("max_fix_gap_s", w.max_fix_gap_s, 0.01, 3600.0);
    r.number("max_ap_sigma_m", w.max_ap_sigma_m, 0.01, 1e4);
    r.number("max_located_sigma_m", w.max_located_sigma_m, 0.01, 1e6);
    r.number("min_rival_cost_gap", w.min_rival_cost_gap, 0.0, 1e6);
    r.number("min_located_cross_spread_m", w.min_located_cross_spread_m, 0.0, 1e4);
    r.integer("min_position_aps", w.min_position_aps, 3, 64);
    r.number("position_interval_s", w.position_interval_s, 0.01, 3600.0);
    r.number("position_window_s", w.position_window_s, 0.01, 3600.0);
    r.number("gnss_fresh_s", w.gnss_fresh_s, 0.0, 3600.0);
    r.boolean("share_observations", w.share_observations);
}

// [engine.wifi.ftm], or the previous release's `ftm = true|false`.
void read_ftm(TableReader& r, engine::WifiFtmConfig& f) {
    const toml::node* n = r.table().get("ftm");
    if (n == nullptr) return;
    if (n->is_boolean()) {
        r.boolean_value(*r.renamed("ftm", {r.dotted("ftm.enabled")}), "ftm", f.enabled);
        return;
    }
    TableReader t = *r.subtable("ftm");
    t.boolean("enabled", f.enabled);
    if (auto l = t.subtable("locator")) read_table(*l, kFtmLocatorFields, f.locator);
    t.finish();
}

// [engine.wifi.synced_aps], or the previous release's synced_ap_* keys and
// `synced_aps = [BSSID, ...]` (read_old_keys passes over a table).
void read_synced_aps(TableReader& r, engine::SyncedApClocks& s) {
    read_old_keys(r, kSyncedApFields, r.dotted("synced_aps"), s);
    const toml::node* n = r.table().get("synced_aps");
    if (n != nullptr && n->is_table()) read_table(*r.subtable("synced_aps"), kSyncedApFields, s);
}

}  // namespace

// thesis_test (a preset, not a field) is read first, so the keys written
// beside it refine the preset instead of being overwritten by it whatever
// their order in the file.
void read_wifi(TableReader r, engine::WifiChainConfig& w) {
    if (const auto* n = r.take("thesis_test")) {
        if (!n->is_integer() || n->as_integer()->get() < 1 || n->as_integer()->get() > 4) {
            r.fail(*n, "thesis_test", "expected a Table 4-1 test number 1-4");
        }
        w = engine::waploc_thesis_test(static_cast<int>(n->as_integer()->get()), w);
    }
    read_chain_fields(r, w);
    read_old_keys(r, kLocatorFields, r.dotted("locator"), w.locator);
    // One GNSS receiver, one τ: the old key set both locators' (see
    // engine::WifiChainConfig::validate).
    if (const auto* n = r.renamed("fix_error_correlation_s", {r.dotted("locator.fix_error_correlation_s"),
                                                              r.dotted("ftm.locator.fix_error_correlation_s")})) {
        r.number_value(*n, "fix_error_correlation_s", w.locator.fix_error_correlation_s, 0.0, 86400.0);
        w.ftm.locator.fix_error_correlation_s = w.locator.fix_error_correlation_s;
    }
    read_old_keys(r, kSyncFields, r.dotted("sync"), w.sync);
    if (auto t = r.subtable("locator")) read_table(*t, kLocatorFields, w.locator);
    if (auto t = r.subtable("sync")) read_table(*t, kSyncFields, w.sync);
    read_ftm(r, w.ftm);
    read_synced_aps(r, w.synced_aps);
    r.finish();
}

}  // namespace seampos::daemon::config_detail
