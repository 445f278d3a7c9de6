// parse_wifi_spec: the scenario's [wifi] table (keys in docs/sim-wifi.md).
#include <map>
#include <stdexcept>
#include <string>

#include "tools/sim/core_toml.hpp"
#include "tools/sim/scenario_parse.hpp"

namespace seampos::sim {

namespace {

void parse_clock_noise(TomlReader& r, ClockNoiseH& h) {
    // h-values are levels of a PSD: non-negative; 1e-6 is far beyond any oscillator.
    r.number("h2", h.h2, 0.0, 1e-6);
    r.number("h1", h.h1, 0.0, 1e-6);
    r.number("h0", h.h0, 0.0, 1e-6);
    r.number("hm1", h.hm1, 0.0, 1e-6);
    r.number("hm2", h.hm2, 0.0, 1e-6);
    r.number("clock_noise_scale", h.scale, 0.0, 1e6);
}

void parse_channel_plan(TomlReader& r, std::map<int, double>& plan) {
    const toml::table* t = r.table("channel_freq_mhz");
    if (t == nullptr) return;
    for (auto&& [key, value] : *t) {
        const std::string name(key.str());
        int channel = 0;
        try {
            std::size_t used = 0;
            channel = std::stoi(name, &used);
            if (used != name.size() || channel < 1 || channel > 255) throw std::invalid_argument(name);
        } catch (const std::exception&) {
            r.fail("channel_freq_mhz." + name, "expected a channel number 1-255 as the key");
        }
        const auto mhz = value.value<double>();
        if (!value.is_number() || !mhz || *mhz < 2000.0 || *mhz > 7200.0) {
            r.fail("channel_freq_mhz." + name, "expected a frequency in MHz (2000-7200)");
        }
        plan[channel] = *mhz;
    }
}

// FTM keys (docs/sim-wifi.md "FTM"); all optional, checked for range here.
void parse_ftm_spec(TomlReader& r, WifiSpec& spec) {
    r.boolean("ftm", spec.ftm);
    r.number("ftm_interval_s", spec.ftm_interval_s, 0.01, 3600.0);
    r.number("ftm_bias_min_m", spec.ftm_bias_min_m, -100.0, 100.0);
    r.number("ftm_bias_max_m", spec.ftm_bias_max_m, -100.0, 100.0);
    if (spec.ftm_bias_max_m < spec.ftm_bias_min_m) r.fail("ftm_bias_max_m", "must not be below ftm_bias_min_m");
    r.number("ftm_sigma_m", spec.ftm_sigma_m, 0.0, 100.0);
    r.number("ftm_nlos_thin_m", spec.ftm_nlos_thin_m, 0.0, 100.0);
    r.number("ftm_nlos_thick_m", spec.ftm_nlos_thick_m, 0.0, 100.0);
}

}  // namespace

WifiSpec parse_wifi_spec(const toml::table* table, const std::string& where) {
    WifiSpec spec;
    if (table == nullptr) return spec;
    TomlReader r(*table, where, "wifi");
    spec.enabled = true;
    r.boolean("enabled", spec.enabled);
    r.number("sensitivity_dbm", spec.sensitivity_dbm, -120.0, 0.0);
    r.number("rssi_sigma_db", spec.rssi_sigma_db, 0.0, 30.0);
    if (r.str("time_reference", spec.time_reference) && spec.time_reference != "gnss" &&
        spec.time_reference != "network") {
        r.fail("time_reference", "expected \"gnss\" or \"network\"");
    }
    r.number("gnss_time_sigma_ns", spec.gnss_time_sigma_ns, 0.0, 1e9);
    r.number("network_time_sigma_ns", spec.network_time_sigma_ns, 0.0, 1e9);
    parse_clock_noise(r, spec.clock_noise);
    r.number("tsf_start_max_s", spec.tsf_start_max_s, 0.0, 1e7);
    if (r.str("ap_clock", spec.ap_clock) && spec.ap_clock != "free" && spec.ap_clock != "synced") {
        r.fail("ap_clock", "expected \"free\" or \"synced\"");
    }
    r.number("ap_resync_s", spec.ap_resync_s, 0.0, 1e7);
    r.number("ap_sync_sigma_ns", spec.ap_sync_sigma_ns, 0.0, 1e6);
    if (r.str("ap_sync_source", spec.ap_sync_source) && spec.ap_sync_source != "utc" &&
        spec.ap_sync_source != "reference-ap") {
        r.fail("ap_sync_source", "expected \"utc\" or \"reference-ap\"");
    }
    r.number("host_latency_us", spec.host_latency_us, 0.0, 1e6);
    r.boolean("channel_access", spec.channel_access);
    parse_channel_plan(r, spec.channel_freq_mhz);
    parse_ftm_spec(r, spec);
    r.finish();
    return spec;
}

}  // namespace seampos::sim
