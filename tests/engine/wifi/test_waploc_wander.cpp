// engine/waploc with a wandering AP clock: the per-reference offsets keep the
// covariance honest where a straight-line clock is overconfident, and a
// straight walk leaves a rival (mirror) minimum that the located rule sees.
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <cmath>
#include <cstdio>
#include <map>
#include <random>
#include <string>
#include <vector>

#include "engine/wifi/sync.hpp"
#include "engine/wifi/waploc.hpp"
#include "tests/engine/wifi/square_walk.hpp"
#include "engine/wifi/chain.hpp"

namespace {

using namespace seampos;
using test::nees_2d;
using test::on_square;
using engine::ApLocator;
using engine::ApLocatorConfig;
using engine::ApObservation;

constexpr std::int64_t kUtc0Ns = 1'428'912'000'000'000'000;
constexpr std::int64_t kThetaNs = 1'427'000'000'987'654'321;
constexpr double kC = engine::kSpeedOfLightMps;

// An AP whose clock offset is a random walk in phase (white FM, h0) on top of
// a constant rate: the thesis's Fig 3-16 oscillator, drawn per trial.
struct WanderingAp {
    Eigen::Vector3d ap{-20.0, 20.0, 3.0};
    double rate_ppb = 6000.0;
    double h0 = engine::kApClockNoise.h0;
    double sigma_t_ns = 6.0;
    double fix_sigma_m = 1.0;
    std::mt19937_64 rng;
    std::normal_distribution<double> n01{0.0, 1.0};
    double wander_ns = 0.0;
    double last_t_s = 0.0;
    double fix_tau_s = 0.0;  // > 0: the fix error is Gauss-Markov with this correlation time
    struct FixError {
        Eigen::Vector3d e = Eigen::Vector3d::Zero();
        double last_t_s = -1e9;
    };
    std::map<std::string, FixError> fix_errors;  // per device

    explicit WanderingAp(std::uint64_t seed) : rng(seed) {}

    double step_clock(double t_s) {
        const double dt = t_s - last_t_s;
        if (dt > 0.0) wander_ns += std::sqrt(h0 / 2.0 * dt) * 1e9 * n01(rng);
        last_t_s = t_s;
        return rate_ppb * t_s + wander_ns;
    }
    // One fix at `rx` at t_s and `n` beacons 0.1 s apart around it, one fix error shared.
    std::vector<ApObservation> fix(const Eigen::Vector3d& rx, double t_s, int n, const std::string& device = "sp1") {
        const Eigen::Vector3d draw = fix_sigma_m * Eigen::Vector3d(n01(rng), n01(rng), 0.0);
        FixError& f = fix_errors[device];
        const double a = fix_tau_s > 0.0 ? std::exp(-(t_s - f.last_t_s) / fix_tau_s) : 0.0;
        f.e = a * f.e + std::sqrt(1.0 - a * a) * draw;
        f.last_t_s = t_s;
        const Eigen::Vector3d err = f.e;
        const std::int64_t epoch = kUtc0Ns + std::llround(t_s * 1e9);
        std::vector<ApObservation> out;
        for (int k = 0; k < n; ++k) {
            const double t = t_s + 0.1 * (k - n / 2);
            const std::int64_t t_ns = kUtc0Ns + std::llround(t * 1e9);
            const double prop_ns = (rx - ap).norm() / kC * 1e9;
            const std::int64_t t_tx = t_ns - kThetaNs - std::llround(step_clock(t));  // before the receive noise
            const std::int64_t t_rx = t_ns + std::llround(prop_ns + sigma_t_ns * n01(rng));
            out.push_back(test::beacon_observation(device, t_tx, t_rx, sigma_t_ns, rx + err, fix_sigma_m, epoch));
        }
        return out;
    }
};

// The square walk (on_square), a reference every 8 s (30 references over
// 240 s, so the clock wanders ~10 m between the first and last).
engine::ApSolution solve_square_walk(std::uint64_t seed, const engine::ClockNoise& model) {
    WanderingAp w(seed);
    ApLocatorConfig cfg;
    cfg.clock = model;
    cfg.max_references = 30;
    ApLocator loc(cfg);
    for (double t = 0.0; t < 240.0; t += 8.0) {
        for (const auto& o : w.fix(on_square(t), t, 10)) loc.add_deferred(o);
    }
    return loc.solve_pending();
}


TEST(WaplocWander, OffsetStatesKeepTheCovarianceHonestWhereALineIsOverconfident) {
    const Eigen::Vector3d truth = WanderingAp(0).ap;
    double nees_wander = 0.0;
    double nees_line = 0.0;
    constexpr int kTrials = 40;
    for (int i = 0; i < kTrials; ++i) {
        const auto a = solve_square_walk(1000 + static_cast<std::uint64_t>(i), engine::kApClockNoise);
        const auto b = solve_square_walk(1000 + static_cast<std::uint64_t>(i), engine::ClockNoise{0.0, 0.0});
        ASSERT_TRUE(a.valid && b.valid) << i;
        nees_wander += nees_2d(a, truth);
        nees_line += nees_2d(b, truth);
    }
    nees_wander /= kTrials;
    nees_line /= kTrials;
    // Two degrees of freedom: a consistent estimator averages 2 (40 trials: ±0.63 at 2σ).
    EXPECT_GT(nees_wander, 1.2);
    EXPECT_LT(nees_wander, 3.2);
    // The straight-line clock treats seven minutes of wander as exact.
    EXPECT_GT(nees_line, 2.0 * nees_wander);
}

// Forty beacons over 4 s at each fix, with timing fine enough that the clock's
// wander dominates, still give a consistent covariance. The rows of one
// reference are one random walk from its epoch, which the solver treats as
// independent rows; a whitening by that random walk alone (tried) came out
// conservative here (NEES 1.4-1.5 over 100 trials against 2.0), because the
// same rows also tell the wander between the references' epochs, which that
// covariance leaves out (docs/waploc.md).
TEST(WaplocWander, DenseBeaconsAtAFixKeepTheCovarianceConsistent) {
    const Eigen::Vector3d truth = WanderingAp(0).ap;
    constexpr int kTrials = 30;
    double nees = 0.0;
    for (int i = 0; i < kTrials; ++i) {
        WanderingAp w(5000 + static_cast<std::uint64_t>(i));
        w.sigma_t_ns = 0.3;
        ApLocatorConfig cfg;
        cfg.max_references = 20;
        cfg.max_pseudoranges_per_reference = 40;
        ApLocator loc(cfg);
        for (double t = 0.0; t < 160.0; t += 8.0) {
            for (const auto& o : w.fix(on_square(t), t, 40)) loc.add_deferred(o);
        }
        const engine::ApSolution s = loc.solve_pending();
        ASSERT_TRUE(s.valid) << i;
        nees += nees_2d(s, truth);
    }
    nees /= kTrials;
    std::printf("dense beacons: mean NEES %.2f over %d trials\n", nees, kTrials);
    // Two degrees of freedom: 2 on average (30 trials: ±0.73 at 2σ).
    EXPECT_GT(nees, 1.2);
    EXPECT_LT(nees, 3.3);
}

// Fix errors that drift slowly (Gauss-Markov over 20 s, as the simulator's),
// a reference every 8 s round the square, and a clock quiet enough (h0 / 100)
// that the fix errors dominate: counted as independent, the references look
// like more looks at the fix error than they are.
WanderingAp with_drifting_fixes(std::uint64_t seed) {
    WanderingAp w(seed);
    w.fix_tau_s = 20.0;
    w.fix_sigma_m = 1.5;
    w.sigma_t_ns = 0.5;
    return w;
}

// Mean NEES of `solve(seed)` over 40 seeds from seed0; −1 when a solution is
// invalid (or, with `needs_prior`, never took a window's prior).
template <typename Solve>
double mean_nees(std::uint64_t seed0, bool needs_prior, Solve solve) {
    const Eigen::Vector3d truth = WanderingAp(0).ap;
    constexpr int kTrials = 40;
    double nees = 0.0;
    for (int i = 0; i < kTrials; ++i) {
        const engine::ApSolution s = solve(seed0 + static_cast<std::uint64_t>(i));
        if (!s.valid || (needs_prior && !s.used_prior)) return -1.0;
        nees += nees_2d(s, truth);
    }
    return nees / kTrials;
}

double nees_with_drifting_fixes(double model_tau_s) {
    return mean_nees(7000, false, [&](std::uint64_t seed) {
        WanderingAp w = with_drifting_fixes(seed);
        w.h0 /= 100.0;
        ApLocatorConfig cfg;
        cfg.max_references = 32;
        cfg.clock = {engine::kApClockNoise.h0 / 100.0, engine::kApClockNoise.h_m2 / 100.0};
        cfg.fix_error_correlation_s = model_tau_s;
        ApLocator loc(cfg);
        for (double t = 0.0; t < 240.0; t += 8.0) {
            for (const auto& o : w.fix(on_square(t + 60.0), t, 10)) loc.add_deferred(o);
        }
        return loc.solve_pending();
    });
}

TEST(WaplocWander, SlowlyDriftingFixErrorsAreNotCountedAsIndependent) {
    const double modelled = nees_with_drifting_fixes(20.0);
    const double independent = nees_with_drifting_fixes(0.0);
    std::printf("fix errors Gauss-Markov over 20 s: mean NEES %.2f with fix_error_correlation_s = 20, %.2f with 0\n",
                modelled, independent);
    ASSERT_GT(modelled, 0.0);
    ASSERT_GT(independent, 0.0);
    // Two degrees of freedom: 2 on average (40 trials: ±0.63 at 2σ).
    EXPECT_GT(modelled, 1.3);
    EXPECT_LT(modelled, 3.0);
    EXPECT_GT(independent, 2.0 * modelled);
}

// Four devices, one on each side of the square, with fix errors Gauss-Markov
// over 20 s, and 10 s clock windows (Table 4-1's re-sync): each window's
// posterior becomes the next one's prior. A window's fixes share most of
// their error with the next window's, so handing on the position alone counts
// that error again in every window; the window hands on each device's fix
// error with it (ApPositionPrior::fix_errors).
double nees_with_clock_windows() {
    return mean_nees(9000, true, [&](std::uint64_t seed) {
        WanderingAp w = with_drifting_fixes(seed);
        ApLocatorConfig cfg;
        cfg.max_references = 32;
        cfg.clock_window_s = 10.0;
        cfg.fix_error_correlation_s = 20.0;
        ApLocator loc(cfg);
        for (double t = 0.0; t < 150.0; t += 2.0) {
            for (int d = 0; d < 4; ++d) {
                const std::string device = "sp" + std::to_string(d + 1);
                for (const auto& o : w.fix(on_square(t + 80.0 * d), t, 5, device)) loc.add_deferred(o);
            }
            loc.solve_pending();  // as engine/wifi_chain does at every fix epoch
        }
        return loc.solve_pending();
    });
}

// Handing on the position alone (the hand-on disabled in an experimental
// build) gave a mean NEES of 6.03 here; fix errors modelled as independent
// (fix_error_correlation_s = 0) 23.90. One run only: it is the slowest unit
// test under ASan.
TEST(WaplocWander, ClockWindowsHandOnTheFixErrorsWithThePosition) {
    const double nees = nees_with_clock_windows();
    std::printf("10 s clock windows, fix errors Gauss-Markov over 20 s: mean NEES %.2f\n", nees);
    ASSERT_GT(nees, 0.0);
    // Two degrees of freedom: 2 on average (40 trials: ±0.63 at 2σ).
    EXPECT_GT(nees, 1.3);
    EXPECT_LT(nees, 3.0);
}

// One walker round the square with Table 4-1 test 4's locator (7 references
// replaced by the bound, 10 s windows) and no prior. Each 10 s of walk is a
// straight line, so the first window that can hand on a prior decides what
// the chain keeps: without the linearity rule a window with σ_h of a few metres
// 15-40 m from the walk handed on estimates 20-45 m off, and the windows
// after it tightened them without moving them. Without the rule, with the forced
// close of the old code (an experimental build) 0 of the 2 trials with σ_h ≤ 15 m
// were within 3σ_h, 40-49 m off; with this code 4 of 4, 0.8-4.1 m off. (Ten
// trials with a fix every second and ten beacons per fix: 0 of 6 against 10 of
// 10, but 77 s under ASan.)
TEST(WaplocWander, OneWalkersWindowsHandOnOnlyWhereTheRangesAreLinear) {
    constexpr int kTrials = 4;
    int confident = 0;
    int honest = 0;
    for (int i = 0; i < kTrials; ++i) {
        WanderingAp w(100 + static_cast<std::uint64_t>(i));
        w.fix_tau_s = 20.0;
        w.fix_sigma_m = 1.5;
        w.sigma_t_ns = 1.0;
        ApLocator loc(engine::waploc_thesis_test(4).locator);
        for (double t = 0.0; t < 320.0; t += 2.0) {
            for (const auto& o : w.fix(on_square(t), t, 4)) loc.add_deferred(o);
            loc.solve_pending();
        }
        const engine::ApSolution s = loc.solve_pending();
        const double sigma_h = std::sqrt(s.cov_enu_m2(0, 0) + s.cov_enu_m2(1, 1));
        const double err = (s.ap_enu_m - w.ap).head<2>().norm();
        std::printf("trial %d: error %.2f m, σ_h %.2f m, prior %d\n", i, err, sigma_h, int(s.used_prior));
        if (!s.valid || sigma_h > 15.0) continue;
        ++confident;
        if (err <= 3.0 * sigma_h) ++honest;
    }
    EXPECT_GE(confident, kTrials / 2);
    EXPECT_GE(honest, confident * 8 / 10) << honest << " of " << confident;
}

TEST(WaplocWander, StraightWalkLeavesARivalMinimumThatBlocksLocation) {
    WanderingAp w(7);
    ApLocator loc;
    // The first side only (80 s straight, the AP 20 m off it): its mirror image fits as well.
    for (double t = 0.0; t < 80.0; t += 4.0) {
        for (const auto& o : w.fix(on_square(t), t, 10)) loc.add_deferred(o);
    }
    const engine::ApSolution straight = loc.solve_pending();
    ASSERT_TRUE(straight.valid);
    EXPECT_LT(straight.cross_spread_m, 1.0);
    const engine::WifiChainConfig chain;
    EXPECT_FALSE(engine::counts_as_located(straight, chain))
        << "gap " << straight.rival_cost_gap << " at " << straight.ap_enu_m.transpose();
    // The rest of the square resolves the side.
    for (double t = 80.0; t < 320.0; t += 4.0) {
        for (const auto& o : w.fix(on_square(t), t, 10)) loc.add_deferred(o);
    }
    const engine::ApSolution turned = loc.solve_pending();
    ASSERT_TRUE(turned.valid);
    EXPECT_TRUE(engine::counts_as_located(turned, chain))
        << "gap " << turned.rival_cost_gap << " spread " << turned.cross_spread_m;
    EXPECT_LT((turned.ap_enu_m - w.ap).head<2>().norm(),
              4.0 * std::sqrt(turned.cov_enu_m2(0, 0) + turned.cov_enu_m2(1, 1)));
}

}  // namespace
