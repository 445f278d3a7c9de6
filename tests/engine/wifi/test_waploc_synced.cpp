// engine/waploc with UTC-synced AP clocks (ApOffsetPrior): a clock set once
// and then free-running, and a clock held by a servo (Gauss-Markov error). The
// prior must shrink the bound and the covariance must stay honest (NEES).
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "engine/wifi/sync.hpp"
#include "engine/wifi/waploc.hpp"
#include "engine/wifi/waploc_problem.hpp"
#include "engine/wifi/position.hpp"
#include "tests/engine/wifi/square_walk.hpp"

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
    // Re-copied (copy_s > 0): x = the reference's offset (x_ns, set once and
    // white FM) at the last copy, plus the AP's own white FM since (departure_ns).
    double copy_s = 0.0;
    double departure_ns = 0.0;
    double next_copy_s = 0.0;
    // A step of the AP clock (a TSF reset) at step_at_s.
    double step_at_s = 1e300;
    double step_ns = 0.0;

    SyncedAp(std::uint64_t seed, double sigma, double tau) : sigma_ns(sigma), tau_s(tau), rng(seed) {
        x_ns = sigma_ns * n01(rng);
    }
    double wander_ns(double dt) { return std::sqrt(h0 / 2.0 * dt) * 1e9 * n01(rng); }
    double step_recopied(double t_s) {
        if (t_s <= last_t_s) return x_ns + departure_ns;
        while (next_copy_s <= t_s) {
            x_ns += wander_ns(next_copy_s - last_t_s);
            last_t_s = next_copy_s;
            departure_ns = 0.0;
            next_copy_s += copy_s;
        }
        x_ns += wander_ns(t_s - last_t_s);
        departure_ns += wander_ns(t_s - last_t_s);
        last_t_s = t_s;
        return x_ns + departure_ns;
    }
    double step_clock(double t_s) {
        return (copy_s > 0.0 ? step_recopied(t_s) : step_free_or_held(t_s)) + (t_s >= step_at_s ? step_ns : 0.0);
    }
    double step_free_or_held(double t_s) {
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
    std::vector<ApObservation> fix(const Eigen::Vector3d& rx, double t_s, int n, const std::string& device = "sp1") {
        const Eigen::Vector3d err = fix_sigma_m * Eigen::Vector3d(n01(rng), n01(rng), 0.0);
        std::vector<ApObservation> out;
        for (int k = 0; k < n; ++k) {
            const double t = t_s + 0.1 * (k - n / 2);
            const std::int64_t t_ns = kUtc0Ns + std::llround(t * 1e9);
            const std::int64_t t_tx = t_ns - std::llround(step_clock(t));  // before the receive noise
            const std::int64_t t_rx = t_ns + std::llround((rx - ap).norm() / kC * 1e9 + sigma_t_ns * n01(rng));
            out.push_back(test::beacon_observation(device, t_tx, t_rx, sigma_t_ns, rx + err, fix_sigma_m,
                                                   kUtc0Ns + std::llround(t_s * 1e9)));
        }
        return out;
    }
};

struct Trial {
    engine::ApSolution solution;
    double bound_m = 0.0;
    engine::ApLocatorCounters counters;
};

// A reference every 8 s over the first 200 s, 10 beacons each.
Trial walk(SyncedAp& w, const std::optional<ApOffsetPrior>& prior, double rate_sigma_mps, ApLocatorConfig cfg = {}) {
    cfg.max_references = 25;
    ApLocator loc(cfg);
    if (prior) {
        loc.set_offset_prior(*prior);
        loc.set_drift_prior(0.0, rate_sigma_mps);
    }
    for (double t = 0.0; t < 200.0; t += 8.0) {
        for (const auto& o : w.fix(on_square(t), t, 10)) loc.add_deferred(o);
    }
    Trial out{loc.solve_pending(), 0.0, loc.counters()};
    out.bound_m = loc.position_bound_m(w.ap).value_or(std::nan(""));
    return out;
}


struct Summary {
    double nees = 0.0;
    double bound_m = 0.0;
    double rmse_m = 0.0;
};

Summary trials(double sigma_ns, double tau_s, const std::optional<ApOffsetPrior>& prior, double rate_sigma_mps,
               double copy_s = 0.0) {
    constexpr int kTrials = 40;
    Summary s;
    for (int i = 0; i < kTrials; ++i) {
        SyncedAp w(500 + static_cast<std::uint64_t>(i), sigma_ns, tau_s);
        w.copy_s = copy_s;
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

// A clock that copies one reference again and again (the thesis's Net-time
// re-synced every 10 s, Table 4-1 tests 3-4; here every 20 s) steps back onto
// it at each copy: between references 8 s apart it moves by its own wander
// since the last copy as well as the reference's, which a set-once clock's
// random walk does not say. Modelled (ApOffsetPrior::copy_interval_s: σ² =
// h0/2 · T/2 on average, shared by (1 − Δt/T)²₊), the NEES stays honest and
// the error is smaller; without it the bound is overconfident.
TEST(WaplocSynced, AClockThatRecopiesAReferenceDepartsFromItBetweenCopies) {
    const double rate_sigma_mps = 1e-9 * kC;
    constexpr double kCopyS = 20.0;
    ApOffsetPrior modelled{0.0, 20.0, 0.0};
    modelled.copy_interval_s = kCopyS;  // copied exactly: copy_sigma_ns 0
    const double departure_ns = std::sqrt(engine::copy_departure_cov_ns2(modelled, engine::kApClockNoise, 0.0));
    const Summary with = trials(20.0, 0.0, modelled, rate_sigma_mps, kCopyS);
    const Summary without = trials(20.0, 0.0, ApOffsetPrior{0.0, 20.0, 0.0}, rate_sigma_mps, kCopyS);
    std::printf("re-copied every %.0f s (departure %.2f ns): modelled bound %.2f rmse %.2f nees %.2f | "
                "unmodelled bound %.2f rmse %.2f nees %.2f\n",
                kCopyS, departure_ns, with.bound_m, with.rmse_m, with.nees, without.bound_m, without.rmse_m, without.nees);
    EXPECT_GT(with.nees, 1.0);
    EXPECT_LT(with.nees, 3.5);
    EXPECT_GT(without.nees, 1.3 * with.nees);
    EXPECT_LT(with.rmse_m, without.rmse_m);
    EXPECT_GT(with.bound_m, without.bound_m);
}

// A carried clock (ApLocatorConfig::carry_clock) reaches the next window
// through the two-state clock model: b0' = b0 + b1·Δt + the anchors'
// difference, its covariance F·P·Fᵀ + Q, jointly with the position.
TEST(WaplocSynced, ACarriedClockReachesTheNextWindowThroughTheClockModel) {
    ApLocatorConfig cfg;
    cfg.carry_clock = true;
    engine::ApPositionPrior prior{{1.0, 2.0, 0.0}, 4.0 * Eigen::Matrix3d::Identity(), false, {}, {}, {}};
    prior.from_closed_window = true;
    prior.clock = engine::ApCarriedClock{hal::utc_from_ns(kUtc0Ns), 1'000, true};
    prior.joint_mean.resize(5);
    prior.joint_mean << 1.0, 2.0, 0.0, 30.0, 0.5;  // b0 30 m, b1 0.5 m/s
    prior.joint_cov = engine::ApPriorMat::Identity(5, 5);
    prior.joint_cov.topLeftCorner<3, 3>() *= 4.0;
    prior.joint_cov(0, 3) = prior.joint_cov(3, 0) = 0.5;  // east and b0 correlated
    prior.joint_cov(4, 4) = 0.01;
    engine::ApSolveInput in;
    in.prior = prior;
    in.t0_utc = hal::utc_from_ns(kUtc0Ns + 10'000'000'000);  // 10 s on
    in.anchor_ns = 1'100;                                    // 100 ns later: b0 30 m less in its coordinates
    in.references.push_back({});
    const auto pb = engine::waploc_detail::build_problem<4>(in, cfg, 3.0);
    ASSERT_TRUE(pb.clock_carried);
    ASSERT_EQ(pb.joint_idx, (std::vector<int>{0, 1, 2, 3}));
    const double shift_m = -100.0 * engine::kMPerNs;
    EXPECT_NEAR(pb.joint_mean(2), 30.0 + 0.5 * 10.0 + shift_m, 1e-9);
    EXPECT_NEAR(pb.joint_mean(3), 0.5, 1e-12);
    const Eigen::Matrix2d f = engine::clock_model::transition_jacobian(10.0);
    const Eigen::Matrix2d p_clock = prior.joint_cov.block<2, 2>(3, 3);
    const Eigen::Matrix2d expect_cov = f * p_clock * f.transpose() +
                                       engine::clock_model::process_noise(10.0, cfg.clock) * engine::kMPerNs * engine::kMPerNs;
    const engine::ApPriorMat cov = pb.joint_info.ldlt().solve(engine::ApPriorMat::Identity(4, 4));
    EXPECT_NEAR(cov(2, 2), expect_cov(0, 0), 1e-9);
    EXPECT_NEAR(cov(2, 3), expect_cov(0, 1), 1e-9);
    EXPECT_NEAR(cov(0, 2), 0.5, 1e-9);  // F's first row on [b0, b1] keeps east·b0
    const auto carried = engine::waploc_detail::carried_offset(prior, in.t0_utc, in.anchor_ns, cfg.clock);
    ASSERT_TRUE(carried);
    EXPECT_NEAR(carried->b0_m, pb.joint_mean(2), 1e-9);
    EXPECT_NEAR(carried->var_m2, cov(2, 2), 1e-9);
    cfg.carry_clock = false;  // the window learns its clock afresh
    const auto fresh = engine::waploc_detail::build_problem<4>(in, cfg, 3.0);
    EXPECT_FALSE(fresh.clock_carried);
    EXPECT_TRUE(fresh.joint_idx.empty());
}

// Four walkers on the square's four sides, a fix each every 2 s for 150 s,
// 5 beacons each, so that 10 s clock windows close and hand on.
Trial four_walkers(SyncedAp& w, const ApOffsetPrior& prior, const ApLocatorConfig& cfg) {
    ApLocator loc(cfg);
    loc.set_offset_prior(prior);
    loc.set_drift_prior(0.0, 1e-9 * kC);
    for (double t = 0.0; t < 150.0; t += 2.0) {
        for (int d = 0; d < 4; ++d) {
            for (const auto& o : w.fix(on_square(t + 80.0 * d), t, 5, "sp" + std::to_string(d + 1))) loc.add_deferred(o);
        }
        loc.solve_pending();  // as engine/wifi_chain does at every fix epoch
    }
    return Trial{loc.solve_pending(), 0.0, loc.counters()};
}

// With clock windows and a carried clock, a clock that steps (a TSF reset,
// 1 ms) contradicts the carried one at a later window's first pseudorange:
// that window learns its clock afresh, counted, and the AP stays located.
TEST(WaplocSynced, ASteppedClockIsNotCarriedIntoTheNextWindow) {
    ApLocatorConfig cfg;
    cfg.max_references = 32;
    cfg.clock_window_s = 10.0;
    cfg.carry_clock = true;
    const ApOffsetPrior prior{0.0, 6.0, 0.0};
    SyncedAp steady(11, 6.0, 0.0);
    const Trial kept = four_walkers(steady, prior, cfg);
    SyncedAp stepped(11, 6.0, 0.0);
    stepped.step_at_s = 75.0;
    stepped.step_ns = 1e6;
    const Trial dropped = four_walkers(stepped, prior, cfg);
    const double kept_off_m = (kept.solution.ap_enu_m - steady.ap).head<2>().norm();
    const double dropped_off_m = (dropped.solution.ap_enu_m - stepped.ap).head<2>().norm();
    std::printf("carried clock: steady %.2f m off, %llu windows, %llu dropped | stepped %.2f m off, %llu dropped\n",
                kept_off_m, static_cast<unsigned long long>(kept.counters.windows),
                static_cast<unsigned long long>(kept.counters.clock_carries_dropped), dropped_off_m,
                static_cast<unsigned long long>(dropped.counters.clock_carries_dropped));
    EXPECT_GT(kept.counters.windows, 3u);
    EXPECT_EQ(kept.counters.clock_carries_dropped, 0u);
    EXPECT_GE(dropped.counters.clock_carries_dropped, 1u);
    ASSERT_TRUE(dropped.solution.valid);
    EXPECT_LT(dropped_off_m, 3.0 * std::sqrt(dropped.solution.cov_enu_m2.topLeftCorner<2, 2>().trace()));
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
    b.t_tx_ap = hal::ap_tsf_from_ns(kUtc0Ns + 100'000'000'000 - 100);
    b.t_rx_sigma_ns = 6.0;
    const auto r = engine::synced_range(b, t.solution);
    ASSERT_TRUE(r);
    EXPECT_GT(r->range_sigma_m, sigma_m);
    SyncedAp once(7, 6.0, 0.0);
    EXPECT_EQ(walk(once, ApOffsetPrior{0.0, 6.0, 0.0}, 1e-9 * kC).solution.clock_error_var_m2, 0.0);
}

}  // namespace
