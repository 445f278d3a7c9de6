// engine/sync: measurement model Jacobian, NEES on simulated AP clocks, gating,
// restarts and resync, the Allan report, determinism.
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <cmath>
#include <random>

#include "engine/wifi/sync.hpp"
#include "support/numerical_jacobian.hpp"

namespace {

using namespace seampos;
using engine::ApClockSync;
using engine::ApClockSyncConfig;
using engine::BeaconTiming;
using engine::SyncOutcome;

constexpr std::int64_t kUtc0Ns = 1'428'912'000'000'000'000;  // 2015-04-13
constexpr std::int64_t kApBootOffsetNs = 1'428'000'000'123'456'789;  // UTC − AP at t = 0
constexpr std::int64_t kBeaconNs = 102'400'000;

// A simulated AP clock: θ = UTC − AP = whole + frac_ns, with rate (ppb) and the
// two-state power-law noise drawn exactly with the filter's discretisation.
struct SimClock {
    double frac_ns = 0.0;
    double rate_ppb;
    engine::ClockNoise noise;
    std::mt19937_64 rng;
    std::normal_distribution<double> n01{0.0, 1.0};
    SimClock(double rate, engine::ClockNoise nz, std::uint64_t seed) : rate_ppb(rate), noise(nz), rng(seed) {}
    void advance(double dt_s) {
        const Eigen::Matrix2d q = engine::clock_model::process_noise(dt_s, noise);
        Eigen::Vector2d w = Eigen::Vector2d::Zero();
        if (q.trace() > 0.0) w = Eigen::Matrix2d(q.llt().matrixL()) * Eigen::Vector2d(n01(rng), n01(rng));
        frac_ns += rate_ppb * dt_s + w(0);
        rate_ppb += w(1);
    }
};

struct Beacon {
    BeaconTiming timing;
    double true_offset_frac_ns;
    double true_rate_ppb;
};

// One beacon at UTC transmit time t_ns; receive-time error σ_rx, AP stamp rounded to 1 ns.
Beacon make_beacon(SimClock& clk, std::int64_t t_ns, double range_m, double sigma_rx_ns, bool known) {
    const double prop_ns = range_m / engine::kSpeedOfLightMps * 1e9;
    const double ap_ns_rel = -clk.frac_ns;  // AP = UTC − θ
    Beacon b;
    b.timing.t_tx_ap = hal::ap_tsf_from_ns(t_ns - kApBootOffsetNs + std::llround(ap_ns_rel));
    b.timing.t_rx_utc = hal::utc_from_ns(t_ns + std::llround(prop_ns + sigma_rx_ns * clk.n01(clk.rng)));
    b.timing.t_rx_sigma_ns = std::sqrt(sigma_rx_ns * sigma_rx_ns + 2.0 / 12.0);  // two roundings
    b.timing.tx_sigma_ns = 0.0;
    if (known) {
        b.timing.range_m = range_m;
        b.timing.range_sigma_m = 0.0;
    }
    b.true_offset_frac_ns = clk.frac_ns;
    b.true_rate_ppb = clk.rate_ppb;
    return b;
}

double nees(const engine::ApClockState& s, const Beacon& b) {
    const double e0 = static_cast<double>(s.offset_ns - kApBootOffsetNs) + s.offset_frac_ns -
                      b.true_offset_frac_ns;
    const Eigen::Vector2d e(e0, s.rate_ppb - b.true_rate_ppb);
    return e.dot(s.cov_ns_ppb.ldlt().solve(e));
}

TEST(SyncModel, JacobianMatchesNumerical) {
    const Eigen::Vector2d x(12.5, 6000.0);
    const double range = 37.0;
    const Eigen::RowVector2d j = engine::sync_model::measurement_jacobian();
    const Eigen::MatrixXd num = test::numerical_jacobian(
        [&](const Eigen::Vector2d& s) { return engine::sync_model::measurement(s, range); }, x, 1e-3);
    for (int k = 0; k < 2; ++k) EXPECT_NEAR(j(k), num(0, k), 1e-6);
    // The propagation term: 1 m is 3.3356 ns.
    EXPECT_NEAR(engine::sync_model::measurement(x, 1.0) - x(0), 3.33564, 1e-4);
    EXPECT_NEAR(engine::sync_model::measurement_variance(3.0, 4.0, 0.0), 25.0, 1e-12);
}

TEST(Sync, NeesIsAboutOneOnSimulatedClocks) {
    ApClockSyncConfig cfg;
    cfg.noise = {1e-19, 7e-21};  // Table 3-1 × 1e-7 (docs/sim-wifi.md's Fig 3-16 scale)
    cfg.tx_sigma_ns = 0.0;
    double sum = 0.0;
    int count = 0;
    for (std::uint64_t run = 0; run < 150; ++run) {
        SimClock clk(3000.0 + 3000.0 * static_cast<double>(run % 4), cfg.noise, 1000 + run);
        ApClockSync sync(cfg);
        for (int i = 0; i < 400; ++i) {
            if (i > 0) clk.advance(static_cast<double>(kBeaconNs) * 1e-9);
            const Beacon b = make_beacon(clk, kUtc0Ns + i * kBeaconNs, 25.0, 6.0, true);
            sync.on_beacon(b.timing);
            if (i >= 20 && i % 40 == 0) {
                sum += nees(*sync.state(), b);
                ++count;
            }
        }
        EXPECT_EQ(sync.counters().restarts, 0u);
    }
    const double mean_per_dof = sum / count / 2.0;
    EXPECT_GT(mean_per_dof, 0.8);
    EXPECT_LT(mean_per_dof, 1.2);
}

TEST(Sync, RateIsEstimatedAndPropagationFlagged) {
    ApClockSyncConfig cfg;
    SimClock clk(9000.0, {0.0, 0.0}, 5);
    ApClockSync sync(cfg);
    for (int i = 0; i < 100; ++i) {
        if (i > 0) clk.advance(0.1024);
        sync.on_beacon(make_beacon(clk, kUtc0Ns + i * kBeaconNs, 30.0, 6.0, false).timing);
    }
    const auto s = sync.state();
    ASSERT_TRUE(s);
    EXPECT_TRUE(s->includes_propagation);
    EXPECT_NEAR(s->rate_ppb, 9000.0, 3.0);
    // Without the range, the offset holds d/c (100 ns at 30 m).
    const double off = static_cast<double>(s->offset_ns - kApBootOffsetNs) + s->offset_frac_ns - clk.frac_ns;
    EXPECT_NEAR(off, 30.0 / engine::kSpeedOfLightMps * 1e9, 5.0);
    const hal::ApTsfTime t_ap =
        hal::ap_tsf_from_ns(kUtc0Ns + 99 * kBeaconNs - kApBootOffsetNs - std::llround(clk.frac_ns));
    const auto utc = sync.ap_to_utc(t_ap);
    ASSERT_TRUE(utc);
    EXPECT_NEAR(static_cast<double>(hal::to_ns(utc->t_utc) - (kUtc0Ns + 99 * kBeaconNs)), 100.0, 6.0);
}

// With the range known, the state carries the σ of the propagation it took
// out (the fix's line-of-sight error) as the last beacon gave it; without, 0.
TEST(Sync, StateCarriesThePropagationSigmaOfItsLatestRange) {
    SimClock clk(9000.0, {0.0, 0.0}, 6);
    ApClockSync sync{ApClockSyncConfig{}};
    for (int i = 0; i < 20; ++i) {
        if (i > 0) clk.advance(0.1024);
        Beacon b = make_beacon(clk, kUtc0Ns + i * kBeaconNs, 30.0, 6.0, true);
        b.timing.range_sigma_m = 1.0 + 0.1 * i;
        sync.on_beacon(b.timing);
    }
    ASSERT_TRUE(sync.state());
    EXPECT_NEAR(sync.state()->propagation_sigma_ns, 2.9 / engine::kSpeedOfLightMps * 1e9, 1e-9);
    ApClockSync unknown{ApClockSyncConfig{}};
    unknown.on_beacon(make_beacon(clk, kUtc0Ns + 30 * kBeaconNs, 30.0, 6.0, false).timing);
    EXPECT_EQ(unknown.state()->propagation_sigma_ns, 0.0);
}

TEST(Sync, GatesOutliersAndCountsThem) {
    ApClockSyncConfig cfg;
    SimClock clk(6000.0, {0.0, 0.0}, 9);
    ApClockSync sync(cfg);
    int gated = 0;
    for (int i = 0; i < 200; ++i) {
        if (i > 0) clk.advance(0.1024);
        Beacon b = make_beacon(clk, kUtc0Ns + i * kBeaconNs, 20.0, 6.0, true);
        if (i > 50 && i % 25 == 0) {
            b.timing.t_rx_utc += hal::Duration{500};  // 150 m multipath / a late stamp
            ++gated;
        }
        const auto o = sync.on_beacon(b.timing);
        if (i > 50 && i % 25 == 0) {
            EXPECT_EQ(o, SyncOutcome::Gated);
        }
    }
    EXPECT_EQ(sync.counters().gated, static_cast<std::uint64_t>(gated));
    EXPECT_EQ(sync.counters().updates, 200u - 1u - static_cast<std::uint64_t>(gated));
    // Repeated gating (a clock step) restarts the filter after restart_after_gated beacons.
    int i = 200;
    SyncOutcome last = SyncOutcome::Updated;
    for (int k = 0; k < cfg.restart_after_gated; ++k, ++i) {
        clk.advance(0.1024);
        Beacon b = make_beacon(clk, kUtc0Ns + i * kBeaconNs, 20.0, 6.0, true);
        b.timing.t_tx_ap -= hal::Duration{1'000'000};  // AP clock stepped by 1 ms
        last = sync.on_beacon(b.timing);
    }
    EXPECT_EQ(last, SyncOutcome::Started);
    EXPECT_EQ(sync.counters().gated_restarts, 1u);
    // Out of order beacons are refused.
    Beacon old = make_beacon(clk, kUtc0Ns, 20.0, 6.0, true);
    EXPECT_EQ(sync.on_beacon(old.timing), SyncOutcome::OutOfOrder);
}

TEST(Sync, ResyncEveryIntervalAndAfterGaps) {
    ApClockSyncConfig cfg;
    cfg.resync_interval_s = 10.0;
    SimClock clk(3000.0, {0.0, 0.0}, 3);
    ApClockSync sync(cfg);
    std::int64_t t = kUtc0Ns;
    for (int i = 0; i < 300; ++i, t += kBeaconNs) {  // 30.7 s
        if (i > 0) clk.advance(0.1024);
        sync.on_beacon(make_beacon(clk, t, 20.0, 6.0, true).timing);
    }
    EXPECT_EQ(sync.counters().resyncs, 3u);
    EXPECT_NEAR(sync.state()->rate_ppb, 3000.0, 5.0);  // the rate survives a resync
    t += 8 * hal::kNsPerSecond;
    clk.advance(8.0);
    EXPECT_EQ(sync.on_beacon(make_beacon(clk, t, 20.0, 6.0, true).timing), SyncOutcome::Started);
    EXPECT_EQ(sync.counters().gap_restarts, 1u);
    sync.request_resync();
    t += kBeaconNs;
    clk.advance(0.1024);
    EXPECT_EQ(sync.on_beacon(make_beacon(clk, t, 20.0, 6.0, true).timing), SyncOutcome::Started);
    EXPECT_EQ(sync.counters().resyncs, 4u);
}

TEST(Sync, AllanReportSeesWhitePhaseNoise) {
    ApClockSyncConfig cfg;
    SimClock clk(6000.0, {0.0, 0.0}, 21);
    ApClockSync sync(cfg);
    for (int i = 0; i < 1024; ++i) {
        if (i > 0) clk.advance(0.1024);
        sync.on_beacon(make_beacon(clk, kUtc0Ns + i * kBeaconNs, 20.0, 6.0, true).timing);
    }
    const auto report = sync.allan_report();
    ASSERT_GE(report.size(), 5u);
    EXPECT_NEAR(report[0].tau_s, 0.1024, 1e-9);
    // White PM: σ_y(τ) = √3·σx/τ with σx ≈ 6 ns; τ·σ_y stays flat.
    const double sx = 6.0e-9;
    for (const auto& p : report) {
        if (p.terms < 200) continue;
        EXPECT_NEAR(p.adev * p.tau_s / (std::sqrt(3.0) * sx), 1.0, 0.2) << "tau=" << p.tau_s;
    }
}

TEST(Sync, BeaconTimingFromTsfOrVendorIe) {
    engine::ClockMapping m;
    m.t_ref = hal::mono_from_ns(1'000'000'000);
    m.offset_ns = kUtc0Ns;
    m.sigma_ns = 6.0;
    hal::WifiBeacon b;
    b.t_rx = hal::mono_from_ns(1'000'000'000);
    b.tsf_us = 123456;
    auto t = engine::beacon_timing(b, m);
    ASSERT_TRUE(t);
    EXPECT_EQ(hal::to_ns(t->t_tx_ap), 123'456'500);
    ASSERT_TRUE(t->tx_sigma_ns);
    EXPECT_NEAR(*t->tx_sigma_ns, 288.675, 1e-3);
    EXPECT_EQ(hal::to_ns(t->t_rx_utc), kUtc0Ns + 1'000'000'000);
    b.t_tx_ap = hal::ap_tsf_from_ns(123'456'789);
    t = engine::beacon_timing(b, m);
    ASSERT_TRUE(t);
    EXPECT_EQ(hal::to_ns(t->t_tx_ap), 123'456'789);
    EXPECT_FALSE(t->tx_sigma_ns);
}

TEST(Sync, Deterministic) {
    auto run = [] {
        ApClockSyncConfig cfg;
        SimClock clk(6000.0, {1e-19, 7e-21}, 77);
        ApClockSync sync(cfg);
        for (int i = 0; i < 300; ++i) {
            if (i > 0) clk.advance(0.1024);
            sync.on_beacon(make_beacon(clk, kUtc0Ns + i * kBeaconNs, 20.0, 6.0, true).timing);
        }
        return *sync.state();
    };
    const auto a = run();
    const auto b = run();
    EXPECT_EQ(a.offset_ns, b.offset_ns);
    EXPECT_EQ(a.offset_frac_ns, b.offset_frac_ns);
    EXPECT_EQ(a.rate_ppb, b.rate_ppb);
    EXPECT_EQ(a.cov_ns_ppb, b.cov_ns_ppb);
}

}  // namespace
