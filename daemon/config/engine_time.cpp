// [engine.time]: every device's monotonic → UTC mapper (engine::ClockMapperConfig,
// engine/time/clock_mapper.hpp); [engine.time.noise] its ClockNoise. Keys are
// the field names, in the fields' units. The previous release's [time] table
// (latencies in ms, the gate in sigmas, oscillator_h0 / oscillator_h_m2) is
// still read, each key with a warning naming its new key.
#include <cmath>

#include "daemon/config/table_reader.hpp"

namespace seampos::daemon::config_detail {
namespace {

void labelling_value(const TableReader& r, const toml::node& n, std::string_view key, engine::PpsLabelling& out) {
    const std::string v = n.is_string() ? n.as_string()->get() : std::string();
    if (v == "nmea_after_edge") {
        out = engine::PpsLabelling::NmeaNamesPrecedingEdge;
    } else if (v == "nmea_before_edge") {
        out = engine::PpsLabelling::NmeaNamesFollowingEdge;
    } else {
        r.fail(n, key, "expected \"nmea_after_edge\" or \"nmea_before_edge\"");
    }
}

// Same ranges as the previous release's keys, in the new units.
constexpr double kMaxLatencyNs = 1e9;
constexpr double kMinJitterSigmaNs = 1e4;
constexpr double kMinGateChi2 = 4.0;      // 2 sigma
constexpr double kMaxGateChi2 = 1e4;      // 100 sigma

void read_noise(TableReader r, engine::ClockNoise& noise) {
    r.number("h0", noise.h0, 1e-30, 1e-10);
    r.number("h_m2", noise.h_m2, 1e-35, 1e-10);
    r.finish();
}

}  // namespace

void read_time(TableReader r, engine::ClockMapperConfig& t) {
    if (const auto* n = r.take("labelling")) labelling_value(r, *n, "labelling", t.labelling);
    r.number("pps_sigma_ns", t.pps_sigma_ns, 0.1, 1e8);
    if (const auto* n = r.take("nmea_latency_mean_ns")) {
        double mean_ns = 0.0;
        r.number_value(*n, "nmea_latency_mean_ns", mean_ns, -kMaxLatencyNs, kMaxLatencyNs);
        t.nmea_latency_mean_ns = std::llround(mean_ns);
    }
    r.number("nmea_latency_bias_sigma_ns", t.nmea_latency_bias_sigma_ns, 0.0, kMaxLatencyNs);
    r.number("nmea_latency_jitter_sigma_ns", t.nmea_latency_jitter_sigma_ns, kMinJitterSigmaNs, kMaxLatencyNs);
    r.number("gate_chi2", t.gate_chi2, kMinGateChi2, kMaxGateChi2);
    if (auto noise = r.subtable("noise")) read_noise(*noise, t.noise);
    r.finish();
}

// Latencies were in ms because that is how receivers document them; the
// mapper keeps ns. Converted exactly as the previous release did.
void read_legacy_time(TableReader r, engine::ClockMapperConfig& t) {
    const auto renamed = [&r](std::string_view old_key, std::string_view field) {
        return r.renamed(old_key, {"engine.time." + std::string(field)});
    };
    if (const auto* n = renamed("labelling", "labelling")) labelling_value(r, *n, "labelling", t.labelling);
    if (const auto* n = renamed("pps_sigma_ns", "pps_sigma_ns")) {
        r.number_value(*n, "pps_sigma_ns", t.pps_sigma_ns, 0.1, 1e8);
    }
    double ms = 0.0;
    if (const auto* n = renamed("nmea_latency_mean_ms", "nmea_latency_mean_ns")) {
        r.number_value(*n, "nmea_latency_mean_ms", ms, -1000.0, 1000.0);
        t.nmea_latency_mean_ns = std::llround(ms * 1e6);
    }
    if (const auto* n = renamed("nmea_latency_bias_sigma_ms", "nmea_latency_bias_sigma_ns")) {
        r.number_value(*n, "nmea_latency_bias_sigma_ms", ms, 0.0, 1000.0);
        t.nmea_latency_bias_sigma_ns = ms * 1e6;
    }
    if (const auto* n = renamed("nmea_latency_jitter_sigma_ms", "nmea_latency_jitter_sigma_ns")) {
        r.number_value(*n, "nmea_latency_jitter_sigma_ms", ms, 0.01, 1000.0);
        t.nmea_latency_jitter_sigma_ns = ms * 1e6;
    }
    if (const auto* n = renamed("gate_sigma", "gate_chi2")) {
        double gate_sigma = 0.0;
        r.number_value(*n, "gate_sigma", gate_sigma, 2.0, 100.0);
        t.gate_chi2 = gate_sigma * gate_sigma;
    }
    if (const auto* n = renamed("oscillator_h0", "noise.h0")) r.number_value(*n, "oscillator_h0", t.noise.h0, 1e-30, 1e-10);
    if (const auto* n = renamed("oscillator_h_m2", "noise.h_m2")) {
        r.number_value(*n, "oscillator_h_m2", t.noise.h_m2, 1e-35, 1e-10);
    }
    r.finish();
}

}  // namespace seampos::daemon::config_detail
