// engine/waploc with UTC-synced AP clocks (ApOffsetPrior): a clock set once
// and then free-running, and a clock held by a servo (Gauss-Markov error). The
// prior must shrink the bound and the covariance must stay honest (NEES).
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <cmath>
#include <random>
#include <vector>

#include "engine/sync.hpp"
#include "engine/waploc.hpp"
#include "engine/waploc_problem.hpp"
#include "engine/wifi_position.hpp"
#include "tests/engine_wifi/square_walk.hpp"

namespace {

using namespace seampos;
using test::nees_2d;
using test::on_square;
using engine::ApLocator;
using engine::ApLocatorConfig;
using engine::ApObservation;
using engine::ApOffsetPrior;

constexpr std::int64_t kUtc0Ns = 1'428'912'000'000'000'000;
constexpr double kC = engine::kSpeedOfLightMps;

// An AP whose clock reads UTC − x(t). Once-set (tau_s = 0): x(0) ~ N(0, σ),
// then white FM (h0) as the thesis's oscillator. Held (tau_s > 0): x is
// Gauss-Markov with σ and tau_s, the servo's bounded error.
struct SyncedAp {
    Eigen::Vector3d ap{-20.0, 20.0, 3.0};
    double sigma_ns = 6.0;
    double tau_s = 0.0;
    double h0 = engine::kApClockNoise.h0;
    double sigma_t_ns = 6.0;
    double fix_sigma_m = 1.0;
    std::mt19937_64 rng;
    std::normal_distribution<double> n01{0.0, 1.0};
    double x_ns = 0.0;
    double last_t_s = 0.0;

    SyncedAp(std::uint64_t seed, double sigma, double tau) : sigma_ns(sigma), tau_s(tau), rng(seed) {
        x_ns = sigma_ns * n01(rng);
    }
    double step_clock(double t_s) {
        const double dt = t_s - last_t_s;
        last_t_s = t_s;
        if (dt <= 0.0) return x_ns;
        if (tau_s > 0.0) {
            const double a = std::exp(-dt / tau_s);
            x_ns = a * x_ns + std::sqrt(1.0 - a * a) * sigma_ns * n01(rng);
        } else {
            x_ns += std::sqrt(h0 / 2.0 * dt) * 1e9 * n01(rng);
        }
        return x_ns;
    }
    // One fix at rx at t_s with n beacons 0.1 s apart around it.
    std::vector<ApObservation> fix(const Eigen::Vector3d& rx, double t_s, int n) {
        const Eigen::Vector3d err = fix_sigma_m * Eigen::Vector3d(n01(rng), n01(rng), 0.0);
        std::vector<ApObservation> out;
        for (int k = 0; k < n; ++k) {
            const double t = t_s + 0.1 * (k - n / 2);
            const std::int64_t t_ns = kUtc0Ns + std::llround(t * 1e9);
            const std::int64_t t_tx = t_ns - std::llround(step_clock(t));  // before the receive noise
            const std::int64_t t_rx = t_ns + std::llround((rx - ap).norm() / kC * 1e9 + sigma_t_ns * n01(rng));
            out.push_back(test::beacon_observation("sp1", t_tx, t_rx, sigma_t_ns, rx + err, fix_sigma_m,
                                                   kUtc0Ns + std::llround(t_s * 1e9)));
        }
        return out;
    }
};

struct Trial {
    engine::ApSolution solution;
    double bound_m = 0.0;
};

// A reference every 8 s over the first 200 s, 10 beacons each.
Trial walk(SyncedAp& w, const std::optional<ApOffsetPrior>& prior, double rate_sigma_mps) {
    ApLocatorConfig cfg;
    cfg.max_references = 25;
    ApLocator loc(cfg);
    if (prior) {
        loc.set_offset_prior(*prior);
        loc.set_drift_prior(0.0, rate_sigma_mps);
    }
    for (double t = 0.0; t < 200.0; t += 8.0) {
        for (const auto& o : w.fix(on_square(t), t, 10)) loc.add_deferred(o);
    }
    Trial out{loc.solve_pending(), 0.0};
    out.bound_m = loc.position_bound_m(w.ap).value_or(std::nan(""));
    return out;
}


struct Summary {
    double nees = 0.0;
    double bound_m = 0.0;
    double rmse_m = 0.0;
};

Summary trials(double sigma_ns, double tau_s, const std::optional<ApOffsetPrior>& prior, double rate_sigma_mps) {
    constexpr int kTrials = 40;
    Summary s;
    for (int i = 0; i < kTrials; ++i) {
        SyncedAp w(500 + static_cast<std::uint64_t>(i), sigma_ns, tau_s);
        const Trial t = walk(w, prior, rate_sigma_mps);
        EXPECT_TRUE(t.solution.valid) << i;
        s.nees += nees_2d(t.solution, w.ap) / kTrials;
        s.bound_m += t.bound_m / kTrials;
        s.rmse_m += (t.solution.ap_enu_m - w.ap).head<2>().squaredNorm() / kTrials;
    }
    s.rmse_m = std::sqrt(s.rmse_m);
    return s;
}

// A clock set once to UTC (6 ns) and free after: knowing b0 and b1 shrinks
// the bound and the error, and the NEES stays near its 2 degrees of freedom.
TEST(WaplocSynced, AClockSetOnceToUtcShrinksTheBoundAndStaysConsistent) {
    const double rate_sigma_mps = 1e-9 * kC;  // 1 ppb
    const Summary free = trials(6.0, 0.0, std::nullopt, 0.0);
    const Summary set = trials(6.0, 0.0, ApOffsetPrior{0.0, 6.0, 0.0}, rate_sigma_mps);
    std::printf("once-set: free bound %.2f rmse %.2f nees %.2f | prior bound %.2f rmse %.2f nees %.2f\n", free.bound_m,
                free.rmse_m, free.nees, set.bound_m, set.rmse_m, set.nees);
    EXPECT_LT(set.bound_m, 0.8 * free.bound_m);
    EXPECT_LT(set.rmse_m, free.rmse_m);
    EXPECT_GT(set.nees, 1.0);
    EXPECT_LT(set.nees, 3.5);
}

// A servo-held clock (σ 30 ns, τ 10 s: 9 m of range, new every few fixes):
// the Gauss-Markov offsets keep the NEES honest, and treating the same clock
// as set once (a random walk from one offset) is overconfident.
TEST(WaplocSynced, AServoHeldClockIsGaussMarkovInTheOffsets) {
    const double rate_sigma_mps = 1e-9 * kC;
    const Summary held = trials(30.0, 10.0, ApOffsetPrior{0.0, 30.0, 10.0}, rate_sigma_mps);
    const Summary as_once = trials(30.0, 10.0, ApOffsetPrior{0.0, 30.0, 0.0}, rate_sigma_mps);
    const Summary free = trials(30.0, 10.0, std::nullopt, 0.0);
    std::printf("held: bound %.2f rmse %.2f nees %.2f | as once-set nees %.2f | free bound %.2f rmse %.2f nees %.2f\n",
                held.bound_m, held.rmse_m, held.nees, as_once.nees, free.bound_m, free.rmse_m, free.nees);
    EXPECT_GT(held.nees, 1.0);
    EXPECT_LT(held.nees, 3.5);
    EXPECT_GT(as_once.nees, 2.0 * held.nees);
    EXPECT_LT(held.bound_m, free.bound_m);
}

// A clock set once runs on from its one setting through every clock window
// (the thesis's Net-time reference, Table 4-1 test 4). A closed window's
// posterior, handed on, has taken the setting's prior in already: the next
// window must not count it again (before, 30 windows took one 58.7 ns setting
// as 30). A stored map entry has not, and a held clock's settings are each new.
TEST(WaplocSynced, AClosedWindowsPosteriorHoldsASetOnceClocksPriorAlready) {
    const ApLocatorConfig cfg;
    engine::ApSolveInput in;
    in.offset = ApOffsetPrior{0.0, 58.7, 0.0};
    engine::ApPositionPrior prior{{1.0, 2.0, 0.0}, 4.0 * Eigen::Matrix3d::Identity(), false, {}, {}, {}};
    const double setting_info = 1.0 / std::pow(58.7 * engine::kMPerNs, 2);
    in.prior = prior;  // a stored map entry
    EXPECT_NEAR(engine::waploc_detail::build_problem<4>(in, cfg, 3.0).prior_info(2, 2), setting_info, 1e-12);
    prior.from_closed_window = true;
    in.prior = prior;
    const auto handed_on = engine::waploc_detail::build_problem<4>(in, cfg, 3.0);
    EXPECT_EQ(handed_on.prior_info(2, 2), 0.0);
    EXPECT_NEAR(handed_on.prior_info(0, 0), 0.25, 1e-12);  // the position still comes in
    in.offset = ApOffsetPrior{0.0, 9.43, 10.0};             // held: each setting a new draw
    EXPECT_GT(engine::waploc_detail::build_problem<4>(in, cfg, 3.0).prior_info(2, 2), 0.0);
}

// A range from a held clock's fit carries the clock's own error (the line
// b0 + b1·t is known to centimetres, the clock about it is not).
TEST(WaplocSynced, RangesFromAHeldClocksFitCarryItsError) {
    SyncedAp w(7, 30.0, 10.0);
    const Trial t = walk(w, ApOffsetPrior{0.0, 30.0, 10.0}, 1e-9 * kC);
    ASSERT_TRUE(t.solution.valid);
    const double sigma_m = 30.0 * engine::kMPerNs;
    EXPECT_DOUBLE_EQ(t.solution.clock_error_var_m2, sigma_m * sigma_m);
    engine::BeaconTiming b;
    b.t_rx_utc = hal::utc_from_ns(kUtc0Ns + 100'000'000'000);
    b.t_tx_ap_ns = kUtc0Ns + 100'000'000'000 - 100;
    b.t_rx_sigma_ns = 6.0;
    const auto r = engine::synced_range(b, t.solution);
    ASSERT_TRUE(r);
    EXPECT_GT(r->range_sigma_m, sigma_m);
    SyncedAp once(7, 6.0, 0.0);
    EXPECT_EQ(walk(once, ApOffsetPrior{0.0, 6.0, 0.0}, 1e-9 * kC).solution.clock_error_var_m2, 0.0);
}

}  // namespace
