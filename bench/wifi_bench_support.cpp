#include "bench/wifi_bench_support.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "engine/wifi/sync.hpp"
#include "tools/sim/core_random.hpp"
#include "tools/sim/random.hpp"
#include "tools/sim/wifi_frame.hpp"

namespace seampos::bench {

namespace {

constexpr double kNsPerS = 1e9;
constexpr double kSquareHalfM = 30.0;
constexpr double kWalkSpeedMps = 1.0;
constexpr double kMaxTsfStartS = 86400.0 * 30;  // an AP that booted up to 30 days ago
constexpr std::int64_t kHostLatencyNs = 45'000;  // end of frame to the kernel's timestamp

std::int64_t llround_ns(double ns) { return std::llround(ns); }

// AP clock at true UTC t: its TSF start plus (1 + (3 + ap) ppm) · elapsed.
std::int64_t ap_clock_ns(std::int64_t tsf_start_ns, std::size_t ap, std::int64_t t_utc_ns) {
    const double ppm = 3.0 + static_cast<double>(ap);
    const auto elapsed = static_cast<double>(t_utc_ns - kUtc0Ns);
    return tsf_start_ns + (t_utc_ns - kUtc0Ns) + llround_ns(elapsed * ppm * 1e-6);
}

sim::MacAddress bssid_of(std::size_t ap) {
    return {0x02, 0x5E, 0xA0, 0x0B, 0x00, static_cast<std::uint8_t>(ap + 1)};
}

// The beacons of one AP over the scenario, encoded.
void append_ap_frames(const WifiBenchScenario& s, std::size_t ap, std::vector<SimFrame>& out) {
    auto clock_rng = sim::make_rng(s.seed, "bench-apclock", ap);
    auto rx_rng = sim::make_rng(s.seed, "bench-wifi-rx", ap);
    const auto tsf_start_ns = llround_ns(sim::uniform(clock_rng, 0.0, kMaxTsfStartS) * kNsPerS);
    const double phase_s = sim::uniform(clock_rng, 0.0, s.beacon_interval_s);
    const Eigen::Vector3d ap_m = ap_position_m(s, ap);
    const auto interval_tu = static_cast<std::uint16_t>(std::lround(s.beacon_interval_s / 1.024e-3));
    for (std::uint64_t k = 0;; ++k) {
        const double t_s = phase_s + static_cast<double>(k) * s.beacon_interval_s;
        if (t_s >= s.duration_s) break;
        const std::int64_t t_tx_ns = kUtc0Ns + llround_ns(t_s * kNsPerS);
        const double range_m = (ap_m - device_position_m(s, t_s)).norm();
        const std::int64_t t_rx_ns = t_tx_ns + llround_ns(range_m / engine::kSpeedOfLightMps * kNsPerS);
        const std::int64_t ap_tx_ns = ap_clock_ns(tsf_start_ns, ap, t_tx_ns);
        sim::RadiotapFields r;
        const std::int64_t t_rx_mono_ns = t_rx_ns - kUtc0Ns + kMono0Ns;
        r.tsft_us = static_cast<std::uint64_t>(t_rx_mono_ns / 1000);
        r.timestamp = static_cast<std::uint64_t>(t_rx_ns + llround_ns(s.rx_sigma_ns * sim::standard_normal(rx_rng)));
        r.timestamp_accuracy = static_cast<std::uint16_t>(std::lround(s.rx_sigma_ns));
        r.channel_freq_mhz = 2412;
        r.dbm_antsignal = static_cast<std::int8_t>(-40 - std::lround(range_m / 2.0));
        sim::BeaconFields b;
        b.bssid = bssid_of(ap);
        b.ssid = "bench-ap" + std::to_string(ap + 1);
        b.channel = 1;
        b.sequence = static_cast<std::uint16_t>(k & 0x0FFF);
        b.tsf_us = static_cast<std::uint64_t>(ap_tx_ns / 1000);
        b.beacon_interval_tu = interval_tu;
        b.tx_time_ns = ap_tx_ns;
        SimFrame f;
        f.bytes = sim::encode_frame(r, b);
        // 1 Mb/s: 8 us per byte of MPDU on air, then the host's latency.
        const auto airtime_ns = static_cast<std::int64_t>((f.bytes.size() - sim::kRadiotapLength) * 8'000);
        f.t_rx_mono_ns = t_rx_mono_ns + airtime_ns + kHostLatencyNs;
        f.t_rx_utc_ns = t_rx_ns;
        f.ap = ap;
        out.push_back(std::move(f));
    }
}

}  // namespace

Eigen::Vector3d ap_position_m(const WifiBenchScenario& s, std::size_t ap) {
    // Evenly spaced along the square's perimeter (8 kSquareHalfM long).
    const double u = 8.0 * kSquareHalfM * static_cast<double>(ap) / static_cast<double>(std::max<std::size_t>(s.aps, 1));
    const double side = 2.0 * kSquareHalfM;
    const double h = kSquareHalfM;
    if (u < side) return {-h + u, -h, 3.0};
    if (u < 2 * side) return {h, -h + (u - side), 3.0};
    if (u < 3 * side) return {h - (u - 2 * side), h, 3.0};
    return {-h, h - (u - 3 * side), 3.0};
}

Eigen::Vector3d device_position_m(const WifiBenchScenario& s, double t_s) {
    const double a = kWalkSpeedMps * t_s / s.walk_radius_m;
    return {s.walk_radius_m * std::cos(a), s.walk_radius_m * std::sin(a), 1.5};
}

std::vector<SimFrame> make_beacon_frames(const WifiBenchScenario& s) {
    std::vector<SimFrame> out;
    for (std::size_t ap = 0; ap < s.aps; ++ap) append_ap_frames(s, ap, out);
    std::stable_sort(out.begin(), out.end(),
                     [](const SimFrame& a, const SimFrame& b) { return a.t_rx_mono_ns < b.t_rx_mono_ns; });
    return out;
}

std::vector<engine::Fix> make_gnss_fixes(const WifiBenchScenario& s, const engine::LocalFrame& frame) {
    auto rng = sim::make_rng(s.seed, "bench-gnss", 0);
    constexpr double kSigmaM = 1.5;
    std::vector<engine::Fix> out;
    for (int k = 0; k <= static_cast<int>(s.duration_s); ++k) {
        engine::Fix f;
        f.device = kDevice;
        const std::int64_t t_ns = kUtc0Ns + static_cast<std::int64_t>(k) * 1'000'000'000;
        f.t_utc = hal::utc_from_ns(t_ns);
        f.t_mono = hal::mono_from_ns(t_ns - kUtc0Ns + kMono0Ns + 100'000'000);  // NMEA arrives 100 ms later
        f.mode = hal::FixMode::Fix3D;
        f.status = 1;
        Eigen::Vector3d p = device_position_m(s, static_cast<double>(k));
        for (int i = 0; i < 3; ++i) p(i) += kSigmaM * sim::standard_normal(rng);
        f.enu_m = p;
        f.cov_enu_m2 = Eigen::Matrix3d::Identity() * kSigmaM * kSigmaM;
        const engine::Geodetic g = frame.to_geodetic(p);
        f.lat_deg = g.lat_deg;
        f.lon_deg = g.lon_deg;
        f.alt_hae_m = g.h_m;
        out.push_back(std::move(f));
    }
    return out;
}

engine::ClockMapping make_clock_mapping() {
    engine::ClockMapping m;
    m.quality = engine::TimeQuality::Pps;
    m.t_ref = hal::mono_from_ns(kMono0Ns);
    m.offset_ns = kUtc0Ns - kMono0Ns;
    m.sigma_ns = 20.0;
    m.sigma_rate_ppb = 0.1;
    m.cov_ns_ppb << 400.0, 0.0, 0.0, 0.01;
    return m;
}

engine::LocalFrame make_local_frame() { return engine::LocalFrame({51.999, -0.987, 146.0}); }

engine::ApSolveInput make_solve_input(const engine::ApLocatorConfig& cfg) {
    engine::ApLocator loc(cfg);
    auto rng = sim::make_rng(1, "bench-apsolve", 0);
    const Eigen::Vector3d ap(12.0, -7.0, 1.5);
    constexpr std::int64_t kThetaNs = 1'427'000'000'987'654'321;
    double t = 0.0;
    for (int i = 0; i < 8; ++i) {
        const double a = 2.0 * std::numbers::pi * i / 8.0;
        const Eigen::Vector3d p(30.0 * std::cos(a), 30.0 * std::sin(a), 1.5);
        for (int k = 0; k < 16; ++k, t += 0.1) {
            engine::ApObservation o;
            o.device = kDevice;
            const std::int64_t tn = kUtc0Ns + std::llround(t * 1e9);
            o.t_tx_ap = hal::ap_tsf_from_ns(tn - kThetaNs - std::llround(9000.0 * t));
            const double tof_ns = (p - ap).norm() / engine::kSpeedOfLightMps * 1e9;
            o.t_rx_utc = hal::utc_from_ns(tn + std::llround(tof_ns + 6.0 * sim::standard_normal(rng)));
            o.t_rx_sigma_ns = 6.0;
            o.rx_enu_m = p;
            loc.add(o);
        }
    }
    engine::ApSolveInput in;
    in.references = loc.references();
    in.t0_utc = loc.solution().t0_utc;
    in.anchor_ns = loc.solution().bias_anchor_ns;
    return in;
}

}  // namespace seampos::bench
