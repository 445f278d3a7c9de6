// Bluetooth error models and the piconet schedule (links, SMSR, reads) on a small
// fake world, so each behaviour is checked against geometry we control.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <map>
#include <set>

#include "tools/sim/bt_errors.hpp"
#include "tools/sim/bt_piconet.hpp"

namespace bt = seampos::sim::bt;
using seampos::sim::BtSpec;
using seampos::sim::ErrorModel;

namespace {

constexpr double kC = bt::kSpeedOfLightMps;

// Devices on the east axis; a wall along x = wall_x_m (if set) between them adds wall_db.
class FakeEnv final : public bt::BtEnvironment {
public:
    using Path = std::function<double(std::int64_t)>;  // east_m at true ns
    FakeEnv(std::vector<Path> paths, double duration_s) : paths_(std::move(paths)), duration_s_(duration_s) {}
    double wall_x_m = 1e9;
    double wall_db = 0.0;
    std::int64_t duration_ns() const override { return std::llround(duration_s_ * 1e9); }
    Eigen::Vector3d position_m(std::size_t d, std::int64_t t) const override { return {paths_.at(d)(t), 0.0, 1.2}; }
    double path_loss_db(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double f) const override {
        const double d_km = std::max((a - b).norm(), 1.0) / 1000.0;
        return 20 * std::log10(d_km) + 20 * std::log10(f) + 32.44 + walls_between(a, b) * wall_db;
    }
    int walls_between(const Eigen::Vector3d& a, const Eigen::Vector3d& b) const override {
        return (a.x() - wall_x_m) * (b.x() - wall_x_m) < 0 ? 1 : 0;
    }
    std::int64_t utc_ns(std::int64_t t) const override { return 1'428'912'000'000'000'000 + t; }

private:
    std::vector<Path> paths_;
    double duration_s_;
};

FakeEnv::Path at(double x) {
    return [x](std::int64_t) { return x; };
}

bt::PiconetConfig config(std::size_t n, ErrorModel model = ErrorModel::Thesis, std::uint64_t seed = 7) {
    bt::PiconetConfig c;
    for (std::size_t i = 0; i < n; ++i) {
        c.members.push_back({i, bt::BdAddr{{0x00, 0x5E, 0xA0, 0x00, 0x00, static_cast<std::uint8_t>(i + 1)}}});
    }
    c.model = model;
    c.seed = seed;
    return c;
}

struct Report {
    std::size_t reporter;
    std::int64_t t_ns;
    bt::RangingReport r;
};
std::vector<Report> reports(const bt::PiconetTrace& trace) {
    std::vector<Report> out;
    for (std::size_t m = 0; m < trace.packets.size(); ++m) {
        for (const auto& p : trace.packets[m]) {
            if (p.h4.size() > 3 && p.h4[0] == bt::kH4Event && p.h4[1] == bt::kEvtVendor) {
                const auto r = bt::parse_ranging_report(p.h4.data() + 3, p.h4.size() - 3);
                EXPECT_TRUE(r);
                if (r) out.push_back({m, p.t_ns, *r});
            }
        }
    }
    std::sort(out.begin(), out.end(), [](const Report& a, const Report& b) { return a.t_ns < b.t_ns; });
    return out;
}
std::size_t count_events(const bt::PiconetTrace& t, std::size_t m, std::uint8_t code) {
    std::size_t n = 0;
    for (const auto& p : t.packets[m]) n += p.h4.size() > 1 && p.h4[0] == bt::kH4Event && p.h4[1] == code;
    return n;
}

TEST(BtErrorModel, HopSyncStatisticsFollowTheModel) {
    const FakeEnv env({at(0.0), at(50.0)}, 600.0);
    const auto trace = bt::simulate_piconet(config(2), env);
    const double sigma = bt::hop_sync_sigma_m(BtSpec{}, 50.0, 0);
    double sum = 0, sum2 = 0;
    for (const auto& r : trace.ranges) {
        sum += r.measured_range_m - r.true_range_m;
        sum2 += std::pow(r.measured_range_m - r.true_range_m, 2);
    }
    const double n = static_cast<double>(trace.ranges.size());
    ASSERT_GT(n, 900);  // 0.625 s rounds over 600 s
    EXPECT_LT(std::abs(sum / n), 4 * sigma / std::sqrt(n));
    EXPECT_NEAR(std::sqrt(sum2 / n), sigma, 0.1 * sigma);
}

TEST(BtErrorModel, HopSyncReportTimesGiveTheRange) {
    const FakeEnv env({at(0.0), at(30.0)}, 20.0);
    for (const auto& rep : reports(bt::simulate_piconet(config(2), env))) {
        const auto& r = rep.r;
        const std::int64_t tof_ns = r.t3_gnss_ns - r.t1_gnss_ns - r.slot_ns - r.processing_delay_ns;
        EXPECT_EQ(r.method, bt::RangingMethod::HopSync);
        EXPECT_EQ(r.tof_half_ns, 2 * tof_ns);
        EXPECT_NEAR(r.range_mm / 1000.0, static_cast<double>(tof_ns) * 1e-9 * kC, 0.001);
        EXPECT_NEAR(r.range_mm / 1000.0, 30.0, 8.0);
    }
}

// Table 5-1 (true vs hop-sync only): the fit must explain the table's errors.
TEST(BtErrorModel, FitReproducesTable51Spread) {
    const double truth[] = {4.50, 7.28, 21.92, 58.83, 50.75, 52.39, 60.09, 73.09, 97.18};
    const double hop[] = {3.35, 8.14, 23.41, 62.94, 48.34, 49.99, 63.30, 75.07, 99.22};
    const BtSpec spec;
    double chi2 = 0, table_ms = 0;
    for (int i = 0; i < 9; ++i) {
        chi2 += std::pow((hop[i] - truth[i]) / bt::hop_sync_sigma_m(spec, truth[i], 0), 2);
        table_ms += std::pow(hop[i] - truth[i], 2) / 9;
    }
    EXPECT_GT(chi2, 2.70);  // chi-square with 9 degrees of freedom, central 95%
    EXPECT_LT(chi2, 19.02);
    // Where does the table's RMS fall among the RMS of 9 simulated errors at the same ranges?
    auto rng = seampos::sim::make_rng(1, "test.table51");
    int below = 0;
    const int trials = 4000;
    for (int k = 0; k < trials; ++k) {
        double ms = 0;
        for (double d : truth) ms += std::pow(bt::hop_sync_sigma_m(spec, d, 0) * bt::standard_normal(rng), 2) / 9;
        below += ms < table_ms;
    }
    EXPECT_GT(below, trials * 0.025);
    EXPECT_LT(below, trials * 0.975);
}

TEST(BtErrorModel, RealisticChannelSoundingQuantisedAndBiasedByWalls) {
    FakeEnv env({at(0.0), at(20.0)}, 300.0);
    env.wall_x_m = 10.0;
    env.wall_db = 10.0;
    const auto trace = bt::simulate_piconet(config(2, ErrorModel::Realistic), env);
    double sum = 0, sum2 = 0;
    for (const auto& rep : reports(trace)) {
        EXPECT_EQ(rep.r.method, bt::RangingMethod::LeCsRoundTrip);
        EXPECT_EQ(rep.r.t1_gnss_ns, 0);
        EXPECT_NEAR(rep.r.range_mm / 1000.0, rep.r.tof_half_ns * 0.5e-9 * kC, 0.001);
        const double e = rep.r.range_mm / 1000.0 - 20.0;
        sum += e;
        sum2 += e * e;
    }
    const double n = static_cast<double>(trace.ranges.size());
    ASSERT_GT(n, 400);
    const BtSpec spec;
    EXPECT_NEAR(sum / n, spec.cs_nlos_bias_per_wall_m, 0.03);
    const double sd = std::sqrt(sum2 / n - std::pow(sum / n, 2));
    // 0.5 ns quantisation (0.15 m steps) adds ~0.043 m in quadrature
    EXPECT_NEAR(sd, std::hypot(spec.cs_sigma_m, 0.15 / std::sqrt(12.0)), 0.02);
}

TEST(BtErrorModel, RssiOnlyRangesInvertTheBudget) {
    auto c = config(2, ErrorModel::Realistic);
    c.spec.realistic_ranging = "rssi";
    const FakeEnv env({at(0.0), at(40.0)}, 120.0);
    std::vector<double> ranges;
    for (const auto& rep : reports(bt::simulate_piconet(c, env))) {
        EXPECT_EQ(rep.r.method, bt::RangingMethod::RssiOnly);
        EXPECT_EQ(rep.r.tof_half_ns, bt::kTofAbsent);
        ranges.push_back(rep.r.range_mm / 1000.0);
    }
    ASSERT_GT(ranges.size(), 100u);
    std::nth_element(ranges.begin(), ranges.begin() + static_cast<long>(ranges.size() / 2), ranges.end());
    EXPECT_NEAR(ranges[ranges.size() / 2], 40.0, 4.0);  // median; 0 dB noise median, 1 dB rounding
}

TEST(BtErrorModel, RssiNoiseIsClippedAtTwoSigma) {
    auto rng = seampos::sim::make_rng(3, "test.rssi");
    int lo = 0, hi = 0;
    for (int i = 0; i < 5000; ++i) {
        const int v = bt::measured_rssi_dbm(-70.0, 3.0, rng);
        ASSERT_GE(v, -76);
        ASSERT_LE(v, -64);
        lo += v == -76;
        hi += v == -64;
    }
    EXPECT_GT(lo, 0);
    EXPECT_GT(hi, 0);
}

TEST(BtPiconet, SmsrRotatesMasterByRssiAndSwitchesRoles) {
    const FakeEnv env({at(0.0), at(160.0), at(10.0), at(40.0)}, 30.0);
    const auto trace = bt::simulate_piconet(config(4), env);
    // one report burst per 0.625 s round; the reporter of each burst is that round's master
    std::vector<std::size_t> masters;
    std::int64_t last = -1'000'000'000;
    for (const auto& rep : reports(trace)) {
        if (rep.t_ns - last > 100'000'000) masters.push_back(rep.reporter);
        last = rep.t_ns;
        EXPECT_EQ(rep.r.role, bt::kRoleMaster);
    }
    ASSERT_GE(masters.size(), 8u);
    const std::vector<std::size_t> cycle{0, 2, 3, 1};  // member 0, then nearest (strongest) first
    for (std::size_t k = 0; k < 8; ++k) EXPECT_EQ(masters[k], cycle[k % 4]) << k;
    // every switch is announced at both ends of the link
    std::size_t role_events = 0;
    for (std::size_t m = 0; m < 4; ++m) role_events += count_events(trace, m, bt::kEvtRoleChange);
    EXPECT_GT(trace.role_changes, 0u);
    EXPECT_EQ(role_events, 2 * trace.role_changes);
}

TEST(BtPiconet, WithoutSmsrTheFirstDeviceIsTheOnlyMaster) {
    auto c = config(3);
    c.spec.smsr = false;
    const FakeEnv env({at(0.0), at(20.0), at(-30.0)}, 20.0);
    const auto trace = bt::simulate_piconet(c, env);
    const auto reps = reports(trace);
    ASSERT_FALSE(reps.empty());
    for (const auto& rep : reps) EXPECT_EQ(rep.reporter, 0u);
    EXPECT_EQ(trace.role_changes, 0u);
    EXPECT_EQ(count_events(trace, 1, bt::kEvtConnectionComplete), 1u);  // star: one link per slave
}

TEST(BtPiconet, LinkDropsOutOfBudgetAndReturnsWithANewHandle) {
    auto c = config(2);
    c.spec.sensitivity_dbm = -62.0;  // free space: lost beyond ~124 m, back inside ~99 m
    const FakeEnv env({at(0.0), [](std::int64_t t) {
                           const double s = static_cast<double>(t) * 1e-9;
                           return s < 100.0 ? 10.0 + 2.0 * s : 210.0 - 2.0 * (s - 100.0);
                       }},
                      200.0);
    const auto trace = bt::simulate_piconet(c, env);
    EXPECT_EQ(trace.disconnections, 1u);
    for (std::size_t m = 0; m < 2; ++m) {
        EXPECT_EQ(count_events(trace, m, bt::kEvtConnectionComplete), 2u);
        EXPECT_EQ(count_events(trace, m, bt::kEvtDisconnectionComplete), 1u);
    }
    std::set<std::uint16_t> handles;
    for (const auto& rep : reports(trace)) {
        handles.insert(rep.r.handle);
        // out of range from ~56.6 s (123 m) until ~156 s (98 m, with the 2 dB hysteresis)
        EXPECT_FALSE(rep.t_ns > 58'000'000'000 && rep.t_ns < 155'000'000'000) << rep.t_ns * 1e-9;
    }
    EXPECT_EQ(handles.size(), 2u);
}

TEST(BtPiconet, DeterministicForASeed) {
    const FakeEnv env({at(0.0), at(25.0), at(50.0)}, 30.0);
    const auto a = bt::simulate_piconet(config(3, ErrorModel::Thesis, 11), env);
    const auto b = bt::simulate_piconet(config(3, ErrorModel::Thesis, 11), env);
    const auto c = bt::simulate_piconet(config(3, ErrorModel::Thesis, 12), env);
    for (std::size_t m = 0; m < 3; ++m) {
        ASSERT_EQ(a.packets[m].size(), b.packets[m].size());
        for (std::size_t i = 0; i < a.packets[m].size(); ++i) {
            ASSERT_EQ(a.packets[m][i].t_ns, b.packets[m][i].t_ns);
            ASSERT_EQ(a.packets[m][i].h4, b.packets[m][i].h4);
        }
    }
    bool differs = false;
    for (std::size_t i = 0; i < a.ranges.size() && i < c.ranges.size(); ++i) {
        differs |= a.ranges[i].measured_range_m != c.ranges[i].measured_range_m;
    }
    EXPECT_TRUE(differs);
}

TEST(BtClock, NativeClockTicksAt3200HzWithin20ppm) {
    for (std::size_t dev = 0; dev < 20; ++dev) {
        const std::uint32_t c0 = bt::native_clock(5, dev, 1'000'000'000);
        const std::uint32_t c1 = bt::native_clock(5, dev, 101'000'000'000);  // 100 s later
        const std::uint32_t ticks = (c1 - c0) & 0x0FFFFFFFu;
        EXPECT_NEAR(static_cast<double>(ticks), 320'000.0, 320'000.0 * 20e-6 + 1.0);
        EXPECT_LE(c1, 0x0FFFFFFFu);
    }
    EXPECT_NE(bt::native_clock(5, 0, 0), bt::native_clock(5, 1, 0));  // own random offsets
}

}  // namespace
