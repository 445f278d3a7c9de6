// parse_bt_spec: the scenario's [bt] table (docs/sim-bt.md lists every key).
#include <set>

#include "tools/sim/core_toml.hpp"
#include "tools/sim/scenario_parse.hpp"

namespace seampos::sim {
namespace {

std::vector<std::vector<std::string>> read_piconets(TomlReader& r) {
    std::vector<std::vector<std::string>> piconets;
    const toml::node* n = r.take("piconets");
    if (n == nullptr) return piconets;
    const toml::array* outer = n->as_array();
    if (outer == nullptr) r.fail("piconets", "expected an array of arrays of device ids");
    std::set<std::string> seen;
    for (const toml::node& inner_node : *outer) {
        const toml::array* inner = inner_node.as_array();
        if (inner == nullptr) r.fail("piconets", "expected an array of arrays of device ids");
        std::vector<std::string> ids;
        for (const toml::node& id : *inner) {
            if (!id.is_string()) r.fail("piconets", "device ids must be strings");
            const std::string s = id.as_string()->get();
            // one controller per device: a device in two piconets would need a scatternet model
            if (!seen.insert(s).second) r.fail("piconets", "device '" + s + "' is in more than one piconet");
            ids.push_back(s);
        }
        if (ids.size() < 2 || ids.size() > 8) r.fail("piconets", "a piconet has 2 to 8 devices (1 master, up to 7 slaves)");
        piconets.push_back(std::move(ids));
    }
    return piconets;
}

void read_thesis_model(TomlReader& r, BtSpec& s) {
    r.number("hop_sigma0_m", s.hop_sigma0_m, 0.0, 1000.0);
    r.number("hop_sigma_per_m", s.hop_sigma_per_m, 0.0, 10.0);
    r.number("hop_sigma_per_wall_m", s.hop_sigma_per_wall_m, 0.0, 100.0);
    r.number("rssi_sigma_db", s.rssi_sigma_db, 0.0, 40.0);
}

void read_realistic_model(TomlReader& r, BtSpec& s) {
    if (r.str("realistic_ranging", s.realistic_ranging) && s.realistic_ranging != "cs" &&
        s.realistic_ranging != "rssi") {
        r.fail("realistic_ranging", "expected \"cs\" or \"rssi\"");
    }
    r.number("cs_sigma_m", s.cs_sigma_m, 0.0, 100.0);
    r.number("cs_nlos_bias_per_wall_m", s.cs_nlos_bias_per_wall_m, 0.0, 100.0);
    r.number("realistic_rssi_sigma_db", s.realistic_rssi_sigma_db, 0.0, 40.0);
    r.number("rssi_path_loss_exponent", s.rssi_path_loss_exponent, 1.0, 6.0);
}

}  // namespace

BtSpec parse_bt_spec(const toml::table* table, const std::string& where) {
    BtSpec s;
    if (table == nullptr) return s;
    TomlReader r(*table, where, "bt");
    r.boolean("enabled", s.enabled);
    s.piconets = read_piconets(r);
    r.boolean("smsr", s.smsr);
    r.number("tx_power_dbm", s.tx_power_dbm, -30.0, 30.0);
    r.number("sensitivity_dbm", s.sensitivity_dbm, -140.0, 0.0);
    r.number("link_hysteresis_db", s.link_hysteresis_db, 0.0, 30.0);
    r.number("freq_mhz", s.freq_mhz, 2402.0, 2480.0);
    // 40 slots leave room for 7 POLL/NULL pairs and the reports before the next round
    r.integer("poll_interval_slots", s.poll_interval_slots, 40, 1 << 20);
    r.integer("processing_delay_ns", s.processing_delay_ns, 0, 10'000'000);
    r.number("host_read_interval_s", s.host_read_interval_s, 0.05, 3600.0);
    r.integer("hci_latency_ns", s.hci_latency_ns, 1'000, 10'000'000);
    read_thesis_model(r, s);
    read_realistic_model(r, s);
    r.finish();
    return s;
}

}  // namespace seampos::sim
