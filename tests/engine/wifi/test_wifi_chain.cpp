// engine/ap_tracker and engine/wifi_chain: the tracker's Jacobian, the chain
// from beacons to located APs and WiFi fixes on a synthetic walk, receive-time
// clock selection, stored APs, the peer path and the Table 4-1 presets.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>

#include "engine/wifi/ap_tracker.hpp"
#include "engine/wifi/chain.hpp"
#include "support/numerical_jacobian.hpp"

namespace {

using namespace seampos;
using engine::WifiChain;

constexpr std::int64_t kUtc0Ns = 1'428'912'000'000'000'000;  // 2015-04-13
constexpr std::int64_t kMono0Ns = 5'000'000'000;              // device boot + 5 s
constexpr double kC = engine::kSpeedOfLightMps;

TEST(ApTrackerModel, JacobianMatchesNumerical) {
    const Eigen::Vector4d x(12.0, -7.0, 350.0, -900.0);
    const Eigen::Vector3d rx(-30.0, 25.0, 1.5);
    const double up = 3.0;
    const Eigen::RowVector4d j = engine::ap_tracker_model::jacobian(x, up, rx);
    const Eigen::MatrixXd num = test::numerical_jacobian(
        [&](const Eigen::Vector4d& s) { return engine::ap_tracker_model::pseudorange(s, up, rx); }, x, 1e-5);
    for (int k = 0; k < 4; ++k) {
        EXPECT_NEAR(j(k), num(0, k), 1e-7) << k;  // b1 enters through the transition, not here
    }
    const Eigen::Matrix4d f = engine::ap_tracker_model::transition(2.0);
    EXPECT_DOUBLE_EQ(f(2, 3), 2.0);
    const Eigen::Matrix4d q = engine::ap_tracker_model::process_noise(2.0, engine::kApClockNoise);
    EXPECT_GT(q(2, 2), 0.0);
    EXPECT_EQ(q(0, 0), 0.0);  // the AP does not move
}

// Four APs on a 40 m square, linear clocks of 3-12 ppm; a device walks an
// 80 m square around them with 1 Hz fixes (0.5 m noise) and hears every
// beacon (100 ms) with a GNSS-disciplined radiotap timestamp (3 ns).
struct Walk {
    std::vector<Eigen::Vector3d> aps{{-20, -20, 3}, {20, -20, 3}, {20, 20, 3}, {-20, 20, 3}};
    std::vector<double> ppm{3, 6, 9, 12};
    std::mt19937_64 rng{7};
    std::normal_distribution<double> n01{0.0, 1.0};
    engine::ClockMapping mapping;
    engine::LocalFrame frame{engine::Geodetic{52.0, -1.0, 100.0}};
    bool utc_clocks = false;  // the APs' clocks read UTC (no offset, no rate error) ...
    double utc_minus_ap_ns = 0.0;  // ... less this, shared (one reference clock's error)

    Walk() {
        mapping.quality = engine::TimeQuality::Pps;
        mapping.t_ref = hal::mono_from_ns(kMono0Ns);
        mapping.offset_ns = kUtc0Ns - kMono0Ns;
        mapping.sigma_ns = 20.0;
    }
    static Eigen::Vector3d position(double t_s) {
        const double s = std::fmod(t_s, 320.0);  // 1 m/s round the 80 m square
        const int side = static_cast<int>(s / 80.0);
        const double f = s - side * 80.0;
        const Eigen::Vector3d corners[4] = {{-40, -40, 1.5}, {40, -40, 1.5}, {40, 40, 1.5}, {-40, 40, 1.5}};
        return corners[side] + (corners[(side + 1) % 4] - corners[side]) * (f / 80.0);
    }
    hal::WifiBeacon beacon(std::size_t ap, double t_s, bool with_timestamp = true) {
        hal::WifiBeacon b;
        b.device = "sp1";
        b.bssid = {0x02, 0x5e, 0xa0, 0x01, 0x00, static_cast<std::uint8_t>(ap + 1)};
        b.ssid = "wap" + std::to_string(ap + 1);
        const std::int64_t t_tx_utc = kUtc0Ns + std::llround(t_s * 1e9);
        const double range = (position(t_s) - aps[ap]).norm();
        const std::int64_t t_rx_utc = t_tx_utc + std::llround(range / kC * 1e9 + 3.0 * n01(rng));
        b.t_tx_ap = hal::ap_tsf_from_ns(utc_clocks ? t_tx_utc - std::llround(utc_minus_ap_ns)
                                                   : t_tx_utc + 777'000'000'000 + std::llround(ppm[ap] * 1e3 * t_s));
        b.tsf_us = static_cast<std::uint64_t>(hal::to_ns(*b.t_tx_ap) / 1000);
        b.t_rx = hal::mono_from_ns(t_rx_utc - mapping.offset_ns + 60'000);  // kernel: 60 us later
        if (with_timestamp) {
            hal::RadiotapTimestamp ts;
            ts.unit = 3;
            ts.value = static_cast<std::uint64_t>(t_rx_utc);
            ts.value_ns = t_rx_utc;
            ts.accuracy = 3;
            b.rx_timestamp = ts;
        }
        return b;
    }
    engine::Fix fix(double t_s) {
        engine::Fix f;
        f.device = "sp1";
        f.t_utc = hal::utc_from_ns(kUtc0Ns + std::llround(t_s * 1e9));
        f.enu_m = position(t_s) + 0.5 * Eigen::Vector3d(n01(rng), n01(rng), 0.0);
        f.cov_enu_m2 = Eigen::Vector3d(0.25, 0.25, 1.0).asDiagonal();
        return f;
    }
    // Runs the chain for duration_s: beacons every 0.1 s, a fix every 1 s.
    std::vector<engine::Fix> run(WifiChain& chain, double duration_s, bool with_fixes = true,
                                 double start_s = 0.0) {
        std::vector<engine::Fix> wifi_fixes;
        for (int k = 0; k < static_cast<int>(duration_s * 10); ++k) {
            const double t = start_s + 0.1 * k;
            if (with_fixes && k % 10 == 0) chain.on_gnss_fix(fix(t), frame);
            for (std::size_t ap = 0; ap < aps.size(); ++ap) {
                auto out = chain.on_beacon(beacon(ap, t + 0.001 * static_cast<double>(ap)), mapping, frame);
                if (out.fix) wifi_fixes.push_back(*out.fix);
            }
        }
        return wifi_fixes;
    }
};

TEST(WifiChain, LocatesApsAndPositionsFromThem) {
    Walk w;
    WifiChain chain;
    const auto fixes = w.run(chain, 330.0);
    ASSERT_EQ(chain.aps().size(), 4u);
    std::size_t i = 0;
    for (const auto& [bssid, rec] : chain.aps()) {
        ASSERT_TRUE(rec.location.valid) << i;
        const double err = (rec.location.ap_enu_m.head<2>() - w.aps[i].head<2>()).norm();
        const double sigma = std::sqrt(rec.location.cov_enu_m2.topLeftCorner<2, 2>().trace());
        EXPECT_LT(err, 2.0) << i;
        EXPECT_LT(err, 4.0 * sigma + 0.3) << i;  // the covariance is not wildly overconfident
        ASSERT_TRUE(rec.clock.has_value());
        EXPECT_FALSE(rec.clock->includes_propagation);  // synced with the located AP's range
        EXPECT_NEAR(rec.clock->rate_ppb, -w.ppm[i] * 1e3, 1.0) << i;
        EXPECT_EQ(rec.devices, std::vector<std::string>{"sp1"});
        ++i;
    }
    EXPECT_EQ(chain.counters().locks, 0u);  // the tracker is opt-in
    EXPECT_EQ(chain.counters().too_coarse, 0u);
    EXPECT_GT(chain.counters().rx_timestamp_used, 0u);
    ASSERT_GE(fixes.size(), 30u);  // about one a second
    // The last minute's WiFi fixes against the truth.
    double sum2 = 0.0;
    int n = 0;
    for (const auto& f : fixes) {
        const double t_s = static_cast<double>(hal::to_ns(*f.t_utc) - kUtc0Ns) * 1e-9;
        if (t_s < 270.0) continue;
        EXPECT_EQ(f.source, engine::FixSource::Wifi);
        sum2 += (f.enu_m.head<2>() - Walk::position(t_s).head<2>()).squaredNorm();
        ++n;
    }
    ASSERT_GT(n, 30);
    EXPECT_LT(std::sqrt(sum2 / n), 2.0);
    // Records changed since a revision: all four, and none after the latest.
    EXPECT_EQ(chain.changed_since(0).size(), 4u);
    EXPECT_TRUE(chain.changed_since(chain.revision()).empty());
}

// APs configured as UTC-synced: on clocks that are, the offset prior locates
// more of them from a 160 s walk (two sides of the square); on clocks 777 s off
// UTC the configuration is contradicted, counted once per AP, and the APs are
// located exactly as without it.
TEST(WifiChain, SyncedApClocksArePriorsOnlyWhereTheClocksAreNearUtc) {
    engine::WifiChainConfig synced;
    synced.synced_aps.offset_sigma_ns = 6.0;
    const auto located = [](const WifiChain& chain, const Walk& w) {
        std::size_t n = 0, i = 0;
        for (const auto& [bssid, rec] : chain.aps()) {
            if (rec.location.valid) {
                EXPECT_LT((rec.location.ap_enu_m - w.aps[i]).head<2>().norm(), 5.0) << i;
                ++n;
            }
            ++i;
        }
        return n;
    };
    Walk on_utc, on_utc_again;
    on_utc.utc_clocks = on_utc_again.utc_clocks = true;
    WifiChain with_prior(synced), without(engine::WifiChainConfig{});
    on_utc.run(with_prior, 160.0);
    on_utc_again.run(without, 160.0);
    EXPECT_EQ(with_prior.counters().synced_contradicted, 0u);
    const std::size_t n_with = located(with_prior, on_utc);
    EXPECT_GE(n_with, 3u);
    EXPECT_GT(n_with, located(without, on_utc_again));

    Walk free_a, free_b;
    engine::WifiChainConfig one = synced;
    one.synced_aps.bssids = {{0x02, 0x5e, 0xa0, 0x01, 0x00, 0x02}};
    WifiChain contradicted(synced), listed(one), plain(engine::WifiChainConfig{});
    Walk free_c;
    free_a.run(contradicted, 100.0);
    free_b.run(plain, 100.0);
    free_c.run(listed, 100.0);
    EXPECT_EQ(contradicted.counters().synced_contradicted, 4u);
    EXPECT_EQ(listed.counters().synced_contradicted, 1u);
    for (const auto& [bssid, rec] : contradicted.aps()) {
        EXPECT_TRUE(rec.synced_contradicted);
        EXPECT_EQ(rec.location.valid, plain.aps().at(bssid).location.valid);
        if (rec.location.valid) {
            EXPECT_EQ(rec.location.ap_enu_m, plain.aps().at(bssid).location.ap_enu_m);
        }
    }
}

// Four APs whose clocks all copy one reference, 45 ns off UTC, and test 1's
// three kept positions per AP: each AP alone has as many unknowns as
// positions, and the 58.7 ns prior leaves its offset loose. Sharing the
// reference's offset (engine/shared_clock) pins it from the other APs' data.
TEST(WifiChain, ApsOnOneReferenceClockLearnItsOffsetFromEachOther) {
    engine::WifiChainConfig alone = engine::waploc_thesis_test(1);
    alone.synced_aps.offset_sigma_ns = 58.7;
    engine::WifiChainConfig shared = alone;
    shared.synced_aps.shared_reference = true;
    const auto run = [](const engine::WifiChainConfig& config, std::vector<double>& offsets_ns) {
        Walk w;
        w.utc_clocks = true;
        w.utc_minus_ap_ns = 45.0;
        WifiChain chain(config);
        w.run(chain, 330.0);
        double sum2 = 0.0;
        std::size_t i = 0;
        for (const auto& [bssid, rec] : chain.aps()) {
            const engine::ApSolution& s = chain.locator(bssid)->solution();
            EXPECT_TRUE(s.valid) << i;
            sum2 += (s.ap_enu_m - w.aps[i++]).head<2>().squaredNorm();
            offsets_ns.push_back(static_cast<double>(s.bias_anchor_ns) + s.b0_m / engine::kMPerNs);
        }
        EXPECT_EQ(chain.counters().shared_clock_rejected, 0u);
        return std::sqrt(sum2 / 4.0);
    };
    std::vector<double> alone_ns, shared_ns;
    const double rms_alone = run(alone, alone_ns);
    const double rms_shared = run(shared, shared_ns);
    std::printf("AP error RMS: alone %.2f m, shared reference %.2f m\n", rms_alone, rms_shared);
    EXPECT_LT(rms_shared, 0.85 * rms_alone);
    double spread_alone = 0.0, spread_shared = 0.0;
    for (std::size_t i = 0; i < 4; ++i) {
        std::printf("AP %zu offset: alone %.1f ns, shared %.1f ns\n", i, alone_ns[i], shared_ns[i]);
        spread_alone += std::abs(alone_ns[i] - 45.0);
        spread_shared += std::abs(shared_ns[i] - 45.0);
    }
    EXPECT_LT(spread_shared, 0.9 * spread_alone);  // the offsets nearer the truth, together
}

TEST(WifiChain, KernelTimeSyncsButLocatesNothing) {
    Walk w;
    engine::WifiChainConfig cfg;
    cfg.rx_clock = engine::RxTimestampClock::Ignore;
    WifiChain chain(cfg);
    w.run(chain, 30.0);
    EXPECT_GT(chain.counters().too_coarse, 1000u);
    EXPECT_EQ(chain.counters().observations, 0u);
    EXPECT_EQ(chain.counters().rx_timestamp_used, 0u);
    for (const auto& [bssid, rec] : chain.aps()) {
        EXPECT_FALSE(rec.location.valid);
        EXPECT_TRUE(rec.clock.has_value());  // 100 us timing still gives the clock rate
    }
}

// The walk's four APs as stored map entries, each known to 0.5 m.
void load_walk_aps(WifiChain& chain, const Walk& w) {
    for (std::size_t i = 0; i < w.aps.size(); ++i) {
        engine::StoredAp s;
        s.bssid = {0x02, 0x5e, 0xa0, 0x01, 0x00, static_cast<std::uint8_t>(i + 1)};
        const engine::Geodetic g = w.frame.to_geodetic(w.aps[i]);
        s.lat_deg = g.lat_deg;
        s.lon_deg = g.lon_deg;
        s.h_m = g.h_m;
        s.cov_enu_m2 = Eigen::Matrix3d::Identity() * 0.25;
        chain.load_ap(s);
    }
}

// Horizontal RMS error of WiFi fixes against the walk's truth.
double fix_rmse_m(const std::vector<engine::Fix>& fixes) {
    double sum2 = 0.0;
    for (const auto& f : fixes) {
        const double t_s = static_cast<double>(hal::to_ns(*f.t_utc) - kUtc0Ns) * 1e-9;
        sum2 += (f.enu_m.head<2>() - Walk::position(t_s).head<2>()).squaredNorm();
    }
    return std::sqrt(sum2 / static_cast<double>(fixes.size()));
}

TEST(WifiChain, StoredApsPositionTheDeviceWithoutLocatingFirst) {
    Walk w;
    WifiChain chain;
    load_walk_aps(chain, w);
    // 20 s with fixes (clock sync against the known positions), then 20 s without.
    w.run(chain, 20.0, true);
    for (const auto& [bssid, rec] : chain.aps()) EXPECT_TRUE(rec.location.valid);
    const auto indoors = w.run(chain, 20.0, false, 20.0);
    ASSERT_GT(indoors.size(), 10u);
    // South of all four APs (HDOP about 3) with clocks extrapolated from the sync.
    for (const auto& f : indoors) {
        const double t_s = static_cast<double>(hal::to_ns(*f.t_utc) - kUtc0Ns) * 1e-9;
        EXPECT_LT((f.enu_m.head<2>() - Walk::position(t_s).head<2>()).norm(), 8.0) << t_s;
    }
    EXPECT_LT(fix_rmse_m(indoors), 3.5);
}

// Servo-held UTC clocks (PTP at the AP): a device that never had a GNSS fix
// near these stored APs positions from them, each range taken as UTC to the
// configured σ. Without the configuration nothing gives their clocks, so no
// fix; on clocks 777 s off UTC the configuration is contradicted and counted.
TEST(WifiChain, ServoHeldUtcClocksPositionFromStoredApsWithoutAnySync) {
    engine::WifiChainConfig held;
    held.synced_aps.offset_sigma_ns = 5.0;
    held.synced_aps.correlation_s = 1.0;
    Walk w;
    w.utc_clocks = true;
    WifiChain chain(held);
    load_walk_aps(chain, w);
    const auto fixes = w.run(chain, 40.0, false);
    ASSERT_GE(fixes.size(), 30u);  // about one a second
    EXPECT_GT(chain.counters().utc_clock_ranges, 1000u);
    EXPECT_EQ(chain.counters().synced_contradicted, 0u);
    // South of all four APs (HDOP about 3), ranges to 5 ns (1.5 m) and APs to 0.5 m.
    const double rmse = fix_rmse_m(fixes);
    std::printf("held UTC clocks: %zu fixes, RMSE %.2f m, sigma_h of the first %.2f m\n", fixes.size(), rmse,
                engine::horizontal_sigma_m(fixes.front().cov_enu_m2));
    EXPECT_LT(rmse, 5.0);
    for (const auto& f : fixes) EXPECT_LT(engine::horizontal_sigma_m(f.cov_enu_m2), 8.0);

    Walk w2;
    w2.utc_clocks = true;
    WifiChain unconfigured;
    load_walk_aps(unconfigured, w2);
    EXPECT_TRUE(w2.run(unconfigured, 40.0, false).empty());
    EXPECT_EQ(unconfigured.counters().utc_clock_ranges, 0u);

    Walk off_utc;
    WifiChain contradicted(held);
    load_walk_aps(contradicted, off_utc);
    EXPECT_TRUE(off_utc.run(contradicted, 40.0, false).empty());
    EXPECT_EQ(contradicted.counters().synced_contradicted, 4u);
    EXPECT_EQ(contradicted.counters().utc_clock_ranges, 0u);
}

TEST(WifiChain, PeerObservationsLocateWithoutOwnFixes) {
    Walk w;
    WifiChain sharer;
    WifiChain listener;
    std::size_t shared = 0;
    // Three sides of the square (240 s): after one side and half of the next,
    // some APs' mirror images still cost too little to rule out.
    for (int k = 0; k < 2400; ++k) {
        const double t = 0.1 * k;
        if (k % 10 == 0) {
            for (const auto& o : sharer.on_gnss_fix(w.fix(t), w.frame)) {
                listener.on_peer_observation("sp1", o, w.frame);
                ++shared;
            }
        }
        for (std::size_t ap = 0; ap < w.aps.size(); ++ap) sharer.on_beacon(w.beacon(ap, t), w.mapping, w.frame);
    }
    EXPECT_GT(shared, 4000u);
    EXPECT_EQ(listener.counters().peer_observations, shared);
    // At least three of four, each near the truth or honest about it: in this
    // world one AP's rival minimum can still cost within the decision gap
    // after three sides, and then the AP is rightly not called located.
    int located = 0;
    for (const auto& [bssid, rec] : listener.aps()) {
        if (!rec.location.valid) continue;
        ++located;
        const std::size_t ap = bssid[5] - 1u;  // Walk::beacon numbers the BSSIDs from 1
        ASSERT_LT(ap, w.aps.size());
        const double err = (rec.location.ap_enu_m.head<2>() - w.aps[ap].head<2>()).norm();
        EXPECT_LT(err, std::max(3.0, 4.0 * engine::horizontal_sigma_m(rec.location.cov_enu_m2)));
    }
    EXPECT_GE(located, 3);
}

TEST(WifiChain, ThesisPresets) {
    const auto t1 = engine::waploc_thesis_test(1);
    EXPECT_EQ(t1.locator.policy, engine::ReferencePolicy::KeepFirst);
    EXPECT_EQ(t1.locator.max_references, 3u);
    EXPECT_DOUBLE_EQ(t1.locator.min_reference_spacing_m, 30.0);
    EXPECT_DOUBLE_EQ(t1.locator.min_cross_spread_m, 10.0);
    EXPECT_FALSE(t1.track_after_lock);
    const auto t4 = engine::waploc_thesis_test(4);
    EXPECT_EQ(t4.locator.policy, engine::ReferencePolicy::ReplaceByHdop);
    EXPECT_EQ(t4.locator.max_references, 7u);
    EXPECT_DOUBLE_EQ(t4.sync.resync_interval_s, 10.0);
    EXPECT_THROW(engine::waploc_thesis_test(5), std::invalid_argument);
}

}  // namespace

// A record drops its location once the locator's latest solution lies outside
// the 99 % ellipse of the two covariances together, and only then.
TEST(WifiChain, LocationIsWithdrawnOnlyWhenTheLocatorMovesOutsideItsEllipse) {
    engine::ApSolution located;
    located.valid = true;
    located.ap_enu_m = {0.0, 0.0, 0.0};
    located.cov_enu_m2 = Eigen::Matrix3d::Identity() * 4.0;  // 2 m per axis
    engine::ApSolution latest = located;
    latest.cov_enu_m2 = Eigen::Matrix3d::Identity() * 4.0;
    // Summed variance 8 m² per axis: the 99 % radius is √(9.21·8) = 8.58 m.
    latest.ap_enu_m = {8.0, 0.0, 0.0};
    EXPECT_FALSE(engine::location_contradicted(latest, located));
    latest.ap_enu_m = {6.2, 6.2, 0.0};  // 8.77 m away
    EXPECT_TRUE(engine::location_contradicted(latest, located));
    // A wide latest solution agrees with anything it covers.
    latest.cov_enu_m2 = Eigen::Matrix3d::Identity() * 400.0;
    EXPECT_FALSE(engine::location_contradicted(latest, located));
    // Nothing to contradict, or nothing to contradict with.
    latest.valid = false;
    EXPECT_FALSE(engine::location_contradicted(latest, located));
    latest.valid = true;
    located.valid = false;
    EXPECT_FALSE(engine::location_contradicted(latest, located));
    located.valid = true;
    latest.cov_enu_m2(0, 0) = std::numeric_limits<double>::infinity();
    EXPECT_FALSE(engine::location_contradicted(latest, located));
}
