// engine/wifi_position: model Jacobian, convergence, the device-bias option,
// and synced ranges from an AP clock state.
#include <gtest/gtest.h>

#include <Eigen/LU>
#include <random>

#include "engine/wifi/position.hpp"
#include "support/numerical_jacobian.hpp"

namespace {

using namespace seampos;
using engine::ApRangeInput;
using engine::WifiPositionConfig;

const std::vector<Eigen::Vector3d> kAps{{-20, -20, 3}, {20, -20, 3}, {20, 20, 3}, {-20, 20, 3}, {0, 35, 3}};

std::vector<ApRangeInput> ranges(const Eigen::Vector3d& dev, double bias_m, double sigma_m,
                                 std::size_t n, std::uint64_t seed) {
    std::mt19937_64 rng(seed);
    std::normal_distribution<double> n01(0.0, 1.0);
    std::vector<ApRangeInput> out;
    for (std::size_t i = 0; i < n; ++i) {
        ApRangeInput r;
        r.ap_enu_m = kAps[i];
        r.ap_cov_enu_m2 = Eigen::Matrix3d::Identity() * 0.25;
        r.range_m = (dev - kAps[i]).norm() + bias_m + sigma_m * n01(rng);
        r.range_sigma_m = sigma_m;
        out.push_back(r);
    }
    return out;
}

TEST(WifiPositionModel, JacobianMatchesNumerical) {
    const Eigen::Vector3d x(3.0, -8.0, 25.0);
    const Eigen::Vector3d ap(-20.0, 15.0, 3.0);
    for (bool bias : {false, true}) {
        const auto j = engine::wifi_position_model::jacobian(x, 1.5, ap, bias);
        const Eigen::MatrixXd num = test::numerical_jacobian(
            [&](const Eigen::Vector3d& s) { return engine::wifi_position_model::range(s, 1.5, ap, bias); }, x, 1e-6);
        for (int k = 0; k < 3; ++k) EXPECT_NEAR(j(k), num(0, k), 1e-6) << k << bias;
    }
}

TEST(WifiPosition, LocatesFromFourAps) {
    const Eigen::Vector3d dev(7.0, -4.0, 1.5);
    WifiPositionConfig cfg;
    cfg.device_up_m = 1.5;
    double nees = 0.0;
    const int runs = 200;
    for (int s = 0; s < runs; ++s) {
        const auto sol = engine::locate_device(ranges(dev, 0.0, 1.8, 4, static_cast<std::uint64_t>(s)), cfg,
                                               Eigen::Vector2d(-60.0, 70.0));
        ASSERT_TRUE(sol.valid);
        EXPECT_TRUE(sol.converged);
        const Eigen::Vector2d e = (sol.enu_m - dev).head<2>();
        nees += e.dot(sol.cov_enu_m2.topLeftCorner<2, 2>().inverse() * e);
        EXPECT_GT(sol.hdop, 0.5);
        EXPECT_LT(sol.hdop, 2.0);
    }
    EXPECT_NEAR(nees / runs / 2.0, 1.0, 0.25);
    EXPECT_FALSE(engine::locate_device(ranges(dev, 0.0, 1.8, 2, 1), cfg).valid);
}

TEST(WifiPosition, EstimatesTheDeviceBiasWhenAsked) {
    const Eigen::Vector3d dev(-5.0, 9.0, 1.5);
    WifiPositionConfig cfg;
    cfg.device_up_m = 1.5;
    cfg.estimate_device_bias = true;
    const auto sol = engine::locate_device(ranges(dev, 40.0, 0.3, 5, 9), cfg);
    ASSERT_TRUE(sol.valid);
    ASSERT_TRUE(sol.bias_m);
    EXPECT_NEAR(*sol.bias_m, 40.0, 1.5);
    EXPECT_LT((sol.enu_m - dev).head<2>().norm(), 1.5);
    // Without the bias column the same ranges pull the fix far off.
    cfg.estimate_device_bias = false;
    const auto wrong = engine::locate_device(ranges(dev, 40.0, 0.3, 5, 9), cfg);
    EXPECT_GT(wrong.residual_rms_m, 5.0);
}

TEST(WifiPosition, SyncedRangeRemovesTheClockOffset) {
    engine::ApClockState clock;
    clock.t_utc = hal::utc_from_ns(1'428'912'000'000'000'000);
    clock.offset_ns = 1'427'000'000'987'654'321;
    clock.offset_frac_ns = 0.25;
    clock.rate_ppb = 6000.0;
    clock.cov_ns_ppb = Eigen::Matrix2d::Identity();
    clock.includes_propagation = false;
    engine::BeaconTiming b;
    const std::int64_t t = hal::to_ns(clock.t_utc) + 2'000'000'000;  // 2 s later: +12000 ns
    const double range_m = 42.0;
    const double prop_ns = range_m / engine::kSpeedOfLightMps * 1e9;
    b.t_rx_utc = hal::utc_from_ns(t + std::llround(prop_ns));
    b.t_tx_ap = hal::ap_tsf_from_ns(t - clock.offset_ns - 12000);
    b.t_rx_sigma_ns = 6.0;
    const auto r = engine::synced_range(b, clock, {}, Eigen::Vector3d::Zero(), Eigen::Matrix3d::Zero());
    ASSERT_TRUE(r);
    EXPECT_NEAR(r->range_m, range_m, 0.3);
    EXPECT_GT(r->range_sigma_m, 6.0 * 0.2998);
    // The propagation the sync took out (the fix's error on the line of sight)
    // is the offset's too: it adds to the range's σ and is common to the AP's ranges.
    clock.propagation_sigma_ns = 10.0;
    const auto with_fix_error = engine::synced_range(b, clock, {}, Eigen::Vector3d::Zero(), Eigen::Matrix3d::Zero());
    ASSERT_TRUE(with_fix_error);
    EXPECT_NEAR(with_fix_error->range_sigma_m * with_fix_error->range_sigma_m,
                r->range_sigma_m * r->range_sigma_m + std::pow(10.0 * engine::kSpeedOfLightMps * 1e-9, 2), 1e-9);
    EXPECT_GT(with_fix_error->common_sigma_m, 10.0 * engine::kSpeedOfLightMps * 1e-9);
    clock.includes_propagation = true;
    EXPECT_FALSE(engine::synced_range(b, clock, {}, Eigen::Vector3d::Zero(), Eigen::Matrix3d::Zero()));
}

// n ranges of one AP with own σ_o and a common σ_c: fully common (an
// estimate's error), their mean with σ² = σ_o²/n + σ_c²; Gauss-Markov (a held
// clock) between two ranges Δt apart, the BLUE of two with correlation
// ρ = exp(−Δt/τ), σ² = (σ_o² + σ_c²(1 + ρ))/2.
TEST(WifiPosition, WindowRangesCombineUnderTheirCommonClockError) {
    const auto range = [](double r_m, double own_m, double common_m, double tau_s) {
        ApRangeInput a;
        a.range_m = r_m;
        a.range_sigma_m = std::hypot(own_m, common_m);
        a.common_sigma_m = common_m;
        a.common_correlation_s = tau_s;
        return a;
    };
    const std::vector<ApRangeInput> five{range(10, 2, 1.5, 0), range(11, 2, 1.5, 0), range(12, 2, 1.5, 0),
                                         range(13, 2, 1.5, 0), range(14, 2, 1.5, 0)};
    const std::vector<hal::UtcTime> t{hal::utc_from_ns(0), hal::utc_from_ns(100'000'000), hal::utc_from_ns(200'000'000),
                                      hal::utc_from_ns(300'000'000), hal::utc_from_ns(400'000'000)};
    const ApRangeInput mean = engine::combine_window_ranges(five, t);
    EXPECT_NEAR(mean.range_m, 12.0, 1e-9);
    EXPECT_NEAR(mean.range_sigma_m, std::sqrt(4.0 / 5.0 + 2.25), 1e-9);

    const double tau_s = 1.0, dt_s = 0.5;
    const std::vector<ApRangeInput> two{range(20, 2, 1.5, tau_s), range(22, 2, 1.5, tau_s)};
    const ApRangeInput held = engine::combine_window_ranges(two, {hal::utc_from_ns(0), hal::utc_from_ns(500'000'000)});
    const double rho = std::exp(-dt_s / tau_s);
    EXPECT_NEAR(held.range_m, 21.0, 1e-9);
    EXPECT_NEAR(held.range_sigma_m, std::sqrt((4.0 + 2.25 * (1.0 + rho)) / 2.0), 1e-9);
    // A lone range is itself.
    const ApRangeInput one = engine::combine_window_ranges({two.front()}, {hal::utc_from_ns(0)});
    EXPECT_DOUBLE_EQ(one.range_m, 20.0);
    EXPECT_NEAR(one.range_sigma_m, two.front().range_sigma_m, 1e-12);
}

}  // namespace
