// engine/waploc: model Jacobians, LM from a poor start, robust loss against
// NLOS, HDOP, dynamic replacement, windows with a prior, 3D, determinism.
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <cmath>
#include <numbers>
#include <random>

#include "engine/wifi/sync.hpp"
#include "engine/wifi/waploc.hpp"
#include "support/numerical_jacobian.hpp"

namespace {

using namespace seampos;
using engine::ApLocator;
using engine::ApLocatorConfig;
using engine::ApObservation;

constexpr std::int64_t kUtc0Ns = 1'428'912'000'000'000'000;
constexpr std::int64_t kThetaNs = 1'427'000'000'987'654'321;  // UTC − AP clock at t0
constexpr double kC = engine::kSpeedOfLightMps;

// A simulated AP: position and clock θ(t) = kThetaNs + rate·t (ns).
struct World {
    Eigen::Vector3d ap{12.0, -7.0, 3.0};
    double rate_ppb = 9000.0;
    double sigma_t_ns = 6.0;
    std::mt19937_64 rng{42};
    std::normal_distribution<double> n01{0.0, 1.0};

    // A beacon heard at true position rx at t (s after kUtc0Ns); nlos_m added to the path.
    ApObservation observe(const std::string& dev, const Eigen::Vector3d& rx, double t_s,
                          double nlos_m = 0.0, double fix_sigma_m = 0.0) {
        const std::int64_t t_ns = kUtc0Ns + std::llround(t_s * 1e9);
        const double theta_rel_ns = rate_ppb * t_s;
        const double prop_ns = ((rx - ap).norm() + nlos_m) / kC * 1e9;
        ApObservation o;
        o.device = dev;
        o.t_tx_ap = hal::ap_tsf_from_ns(t_ns - kThetaNs - std::llround(theta_rel_ns));
        o.t_rx_utc = hal::utc_from_ns(t_ns + std::llround(prop_ns + sigma_t_ns * n01(rng)));
        o.t_rx_sigma_ns = std::sqrt(sigma_t_ns * sigma_t_ns + 2.0 / 12.0);
        o.tx_sigma_ns = 0.0;
        o.rx_enu_m = rx;
        if (fix_sigma_m > 0.0) o.rx_enu_m += fix_sigma_m * Eigen::Vector3d(n01(rng), n01(rng), 0.0);
        o.rx_cov_enu_m2 = Eigen::Matrix3d::Identity() * std::max(fix_sigma_m * fix_sigma_m, 1e-6);
        return o;
    }
};

std::vector<Eigen::Vector3d> ring(int n, double radius_m, const Eigen::Vector3d& centre) {
    std::vector<Eigen::Vector3d> out;
    for (int i = 0; i < n; ++i) {
        const double a = 2.0 * std::numbers::pi * i / n;
        out.push_back(centre + Eigen::Vector3d(radius_m * std::cos(a), radius_m * std::sin(a), -1.5));
    }
    return out;
}

// A solve input from observations at positions (per_ref pseudoranges each, 0.1 s apart).
engine::ApSolveInput window(World& w, const std::vector<Eigen::Vector3d>& pos, int per_ref,
                            const std::vector<double>& nlos = {}) {
    ApLocatorConfig cfg;
    cfg.max_references = 64;
    cfg.max_pseudoranges_per_reference = 64;
    ApLocator loc(cfg);
    double t = 0.0;
    for (std::size_t i = 0; i < pos.size(); ++i) {
        for (int k = 0; k < per_ref; ++k, t += 0.1) {
            loc.add(w.observe("sp1", pos[i], t, i < nlos.size() ? nlos[i] : 0.0));
        }
    }
    engine::ApSolveInput in;
    in.references = loc.references();
    in.t0_utc = hal::utc_from_ns(kUtc0Ns);
    // The anchor the locator chose: the first observation's T_rx − t_tx.
    in.anchor_ns = loc.solution().bias_anchor_ns;
    return in;
}

TEST(WaplocModel, JacobiansMatchNumerical) {
    const Eigen::Vector4d x(3.0, -4.0, 120.0, 2700.0);
    const Eigen::Vector3d rx(-20.0, 15.0, 1.5);
    const double t = 3.7, up = 3.0, h = 1e-6;
    const Eigen::RowVector4d j = engine::waploc_model::jacobian(x, up, rx, t);
    const Eigen::MatrixXd num = test::numerical_jacobian(
        [&](const Eigen::Vector4d& s) { return engine::waploc_model::pseudorange(s, up, rx, t); }, x, h);
    for (int k = 0; k < 4; ++k) EXPECT_NEAR(j(k), num(0, k), 1e-6) << k;
    engine::waploc_model::State3 x3;
    x3 << 3.0, -4.0, 5.0, 120.0, 2700.0;
    const auto j3 = engine::waploc_model::jacobian3(x3, rx, t);
    const Eigen::MatrixXd num3 = test::numerical_jacobian(
        [&](const engine::waploc_model::State3& s) { return engine::waploc_model::pseudorange3(s, rx, t); }, x3, h);
    for (int k = 0; k < 5; ++k) EXPECT_NEAR(j3(k), num3(0, k), 1e-6) << k;
}

TEST(Waploc, ConvergesFromAPoorStart) {
    World w;
    engine::ApSolveInput in = window(w, ring(8, 30.0, {0, 0, 3}), 5);
    in.initial_ap_m = Eigen::Vector3d(-150.0, 220.0, 0.0);
    const auto s = engine::solve_ap(in, ApLocatorConfig{});
    ASSERT_TRUE(s.valid);
    EXPECT_TRUE(s.converged);
    EXPECT_LT((s.ap_enu_m - w.ap).head<2>().norm(), 1.0);
    EXPECT_NEAR(s.b1_mps, kC * w.rate_ppb * 1e-9, 0.5);
    EXPECT_EQ(s.reference_count, 8u);
    EXPECT_EQ(s.pseudorange_count, 40u);
    EXPECT_LT(s.residual_rms_m, 4.0);
    // The covariance is honest: the error is within 4σ on each axis.
    const Eigen::Vector2d e = (s.ap_enu_m - w.ap).head<2>();
    EXPECT_LT(e.dot(s.cov_enu_m2.topLeftCorner<2, 2>().inverse() * e), 16.0);
}

TEST(Waploc, RobustLossRejectsNlosWherePlainLeastSquaresFails) {
    World w;
    const auto pos = ring(8, 30.0, {0, 0, 3});
    engine::ApSolveInput in = window(w, pos, 5, {0.0, 50.0, 0.0, 0.0, 0.0, 50.0});
    ApLocatorConfig ls;
    ls.loss = engine::RobustLoss::None;
    const auto plain = engine::solve_ap(in, ls);
    const auto robust = engine::solve_ap(in, ApLocatorConfig{});
    ASSERT_TRUE(plain.valid);
    ASSERT_TRUE(robust.valid);
    const double e_plain = (plain.ap_enu_m - w.ap).head<2>().norm();
    const double e_robust = (robust.ap_enu_m - w.ap).head<2>().norm();
    EXPECT_GT(e_plain, 5.0);
    EXPECT_LT(e_robust, 1.5);
    EXPECT_GE(robust.outlier_count, 10u);
    EXPECT_LE(robust.outlier_count, 12u);
}

TEST(Waploc, HdopOnASquareMatchesHandComputation) {
    // AP at the centre of a square of references: H rows [±1/√2, ±1/√2, 1],
    // HᵀH = diag(2, 2, 4): HDOP = √(1/2 + 1/2) = 1.
    const std::vector<Eigen::Vector3d> sq{{-10, -10, 0}, {10, -10, 0}, {10, 10, 0}, {-10, 10, 0}};
    EXPECT_NEAR(engine::waploc_hdop(sq, {0, 0, 0}), 1.0, 1e-12);
    // Off centre, by hand with the same rows.
    const Eigen::Vector3d ap(4.0, -2.0, 0.0);
    Eigen::Matrix3d hth = Eigen::Matrix3d::Zero();
    for (const auto& r : sq) {
        const Eigen::Vector3d u = (r - ap).normalized();
        const Eigen::Vector3d row(-u(0), -u(1), 1.0);
        hth += row * row.transpose();
    }
    const Eigen::Matrix3d q = hth.inverse();
    EXPECT_NEAR(engine::waploc_hdop(sq, ap), std::sqrt(q(0, 0) + q(1, 1)), 1e-9);
    // Too few or collinear-along-the-view references are unbounded.
    EXPECT_TRUE(std::isinf(engine::waploc_hdop({sq[0], sq[1]}, ap)));
}

// With a solution, replacement is by the full model's position bound at that
// solution (geometric HDOP plus the fix covariances and the clock's wander):
// a new position enters only where it lowers that bound.
TEST(Waploc, DynamicReplacementNeverIncreasesThePositionBound) {
    World w;
    ApLocatorConfig cfg;
    cfg.max_references = 5;
    cfg.max_pseudoranges_per_reference = 4;
    ApLocator loc(cfg);
    std::mt19937_64 rng(3);
    std::uniform_real_distribution<double> u(-40.0, 40.0);
    double t = 0.0;
    int decisions = 0;
    for (int i = 0; i < 60; ++i) {
        const Eigen::Vector3d p(u(rng), u(rng), 1.5);
        for (int k = 0; k < 3; ++k, t += 0.1) {
            const auto before_refs = loc.reference_positions().size();
            const auto sol = loc.solution();
            const auto before = sol.valid ? loc.position_bound_m(sol.ap_enu_m) : std::nullopt;
            // Deferred: the bound is compared at the same solution, before the re-solve.
            const bool changed = loc.add_deferred(w.observe("sp1", p, t));
            if (before_refs == cfg.max_references && before) {
                ++decisions;
                const auto after = loc.position_bound_m(sol.ap_enu_m);
                ASSERT_TRUE(after.has_value());
                EXPECT_LE(*after, *before + 1e-9);
                if (!changed) {
                    EXPECT_NEAR(*after, *before, 1e-9);  // a declined position leaves it alone
                }
            }
            loc.solve_pending();
        }
    }
    EXPECT_GT(decisions, 100);
    EXPECT_GT(loc.counters().references_replaced, 0u);
    EXPECT_GT(loc.counters().references_declined, 0u);
    EXPECT_EQ(loc.references().size(), cfg.max_references);
    EXPECT_LT((loc.solution().ap_enu_m - w.ap).head<2>().norm(), 2.0);
}

// Thesis Test 1's locator: the first three positions, kept.
ApLocatorConfig keep_first_three() {
    ApLocatorConfig cfg;
    cfg.max_references = 3;
    cfg.policy = engine::ReferencePolicy::KeepFirst;
    return cfg;
}

TEST(Waploc, KeepFirstHoldsTheFirstPositions) {
    World w;
    ApLocator loc(keep_first_three());
    const auto pos = ring(6, 30.0, {0, 0, 3});
    double t = 0.0;
    for (const auto& p : pos)
        for (int k = 0; k < 4; ++k, t += 0.1) loc.add(w.observe("sp1", p, t));
    ASSERT_EQ(loc.references().size(), 3u);
    for (int i = 0; i < 3; ++i) EXPECT_EQ(loc.references()[static_cast<std::size_t>(i)].rx_enu_m, pos[static_cast<std::size_t>(i)]);
    EXPECT_EQ(loc.counters().references_declined, 3u * 4u);
    EXPECT_TRUE(loc.solution().valid);
}

// Keep-first's third position must spread the three by the RMS measure the
// window and located rules read: (40, -20) lies 20 m off the first two's
// line, which the old rule took, but the three spread only 3.4 m RMS.
TEST(Waploc, KeepFirstTakesOnlyAThirdPositionThatSpreadsTheSet) {
    World w;
    ApLocatorConfig cfg = keep_first_three();
    cfg.min_cross_spread_m = 10.0;
    ApLocator loc(cfg);
    const std::vector<Eigen::Vector3d> pos{{-40, -40, 1.5}, {-10, -40, 1.5}, {20, -40, 1.5},
                                           {40, -20, 1.5}, {-10, 0, 1.5}, {-25, -10, 1.5}};
    double t = 0.0;
    for (const auto& p : pos)
        for (int k = 0; k < 4; ++k, t += 0.1) loc.add(w.observe("sp1", p, t));
    ASSERT_EQ(loc.references().size(), 3u);
    EXPECT_EQ(loc.references()[2].rx_enu_m, pos[4]);  // 11.1 m RMS with the first two
    EXPECT_GE(engine::reference_line(loc.reference_positions()).cross_spread_m, 10.0);
    EXPECT_EQ(loc.counters().references_declined, 3u * 4u);
}

// A keep-first window is judged once its set is full: positions 40 s apart
// would otherwise see a 10 s window restarted (at 3 × its length) at its
// second position, and the three would never be one set.
TEST(Waploc, KeepFirstWindowWaitsForItsSetToFill) {
    World w;
    ApLocatorConfig cfg = keep_first_three();
    cfg.clock_window_s = 10.0;
    ApLocator loc(cfg);
    loc.set_drift_prior(kC * w.rate_ppb * 1e-9, 0.01);
    const std::vector<Eigen::Vector3d> pos{{-40, -40, 1.5}, {-10, -40, 1.5}, {-25, 0, 1.5}};
    for (int i = 0; i < 2; ++i) {
        for (int k = 0; k < 10; ++k) loc.add(w.observe("sp1", pos[static_cast<std::size_t>(i)], 40.0 * i + 0.1 * k));
    }
    loc.add(w.observe("sp1", pos[2], 80.0));
    EXPECT_EQ(loc.counters().windows, 1u);
    EXPECT_EQ(loc.references().size(), 3u);
    ASSERT_TRUE(loc.solution().valid);
    EXPECT_LT((loc.solution().ap_enu_m - w.ap).head<2>().norm(), 5.0);
}

TEST(Waploc, PseudorangesFromOnePositionAloneCannotSolve) {
    World w;
    ApLocator loc;
    for (int k = 0; k < 20; ++k) loc.add(w.observe("sp1", {30, 0, 1.5}, 0.1 * k));
    EXPECT_FALSE(loc.solution().valid);
    EXPECT_EQ(loc.references().size(), 1u);
    // Another device at the same place is another reference, not merged.
    loc.add(w.observe("sp2", {30, 0, 1.5}, 2.0));
    EXPECT_EQ(loc.references().size(), 2u);
}

TEST(Waploc, DriftPriorMakesThreeSinglePseudorangesSolvable) {
    World w;
    w.sigma_t_ns = 1.0;
    const auto pos = ring(3, 30.0, {0, 0, 3});
    ApLocator without;
    ApLocator with;
    with.set_drift_prior(kC * w.rate_ppb * 1e-9, 0.01);
    for (std::size_t i = 0; i < pos.size(); ++i) {
        World copy = w;
        without.add(w.observe("sp1", pos[i], 0.5 * static_cast<double>(i)));
        with.add(copy.observe("sp1", pos[i], 0.5 * static_cast<double>(i)));
    }
    EXPECT_FALSE(without.solution().valid);
    ASSERT_TRUE(with.solution().valid);
    EXPECT_LT((with.solution().ap_enu_m - w.ap).head<2>().norm(), 2.0);
}

TEST(Waploc, ClockWindowsCarryThePositionAsPrior) {
    World w;
    w.rate_ppb = 12000.0;
    ApLocatorConfig cfg;
    cfg.clock_window_s = 10.0;
    cfg.max_references = 16;
    cfg.clock = engine::ClockNoise{0.0, 0.0};  // this World's clock is a straight line
    ApLocator loc(cfg);
    // A square walk at 1 m/s around the AP with 1 Hz fixes and 10 beacons per fix.
    double t = 0.0;
    for (int s = 0; s < 160; ++s) {
        const int side = s / 40;
        const double a = -20.0 + (s % 40);
        const Eigen::Vector3d p = side == 0 ? Eigen::Vector3d(a, -20, 1.5)
                                : side == 1 ? Eigen::Vector3d(20, a, 1.5)
                                : side == 2 ? Eigen::Vector3d(-a, 20, 1.5)
                                            : Eigen::Vector3d(-20, -a, 1.5);
        const auto obs_at = w.observe("sp1", p, t, 0.0, 0.5);  // one fix per second
        for (int k = 0; k < 10; ++k, t += 0.1) {
            ApObservation o = w.observe("sp1", p, t);
            o.rx_enu_m = obs_at.rx_enu_m;
            o.rx_cov_enu_m2 = obs_at.rx_cov_enu_m2;
            loc.add(o);
        }
    }
    EXPECT_GE(loc.counters().windows, 5u);
    ASSERT_TRUE(loc.solution().valid);
    EXPECT_TRUE(loc.solution().used_prior);
    const Eigen::Vector2d e = (loc.solution().ap_enu_m - w.ap).head<2>();
    EXPECT_LT(e.norm(), 8.0);  // the first window alone is ambiguous by ~30 m (its mirror)
    const Eigen::Matrix2d cov = loc.solution().cov_enu_m2.topLeftCorner<2, 2>();
    EXPECT_LT(e.dot(cov.ldlt().solve(e)), 16.0);
}

TEST(Waploc, SolvesHeightWhenTheReferencesSpanIt) {
    World w;
    w.ap = {5.0, 5.0, 7.0};
    ApLocatorConfig cfg;
    cfg.allow_3d = true;
    ApLocator loc(cfg);
    double t = 0.0;
    const std::vector<double> floors{0.0, 4.0, 8.0, 12.0};
    int i = 0;
    for (const auto& p : ring(8, 25.0, {0, 0, 0})) {
        const Eigen::Vector3d q(p.x(), p.y(), floors[static_cast<std::size_t>(i++ % 4)]);
        for (int k = 0; k < 5; ++k, t += 0.1) loc.add(w.observe("sp1", q, t));
    }
    ASSERT_TRUE(loc.solution().valid);
    EXPECT_TRUE(loc.solution().three_d);
    EXPECT_LT((loc.solution().ap_enu_m - w.ap).norm(), 2.0);
}

TEST(Waploc, Deterministic) {
    auto run = [] {
        World w;
        ApLocator loc;
        const auto pos = ring(8, 30.0, {0, 0, 3});
        double t = 0.0;
        for (const auto& p : pos)
            for (int k = 0; k < 5; ++k, t += 0.1) loc.add(w.observe("sp1", p, t, 0.0, 1.0));
        return loc.solution();
    };
    const auto a = run();
    const auto b = run();
    EXPECT_EQ(a.ap_enu_m, b.ap_enu_m);
    EXPECT_EQ(a.cov_state, b.cov_state);
    EXPECT_EQ(a.b0_m, b.b0_m);
    EXPECT_EQ(a.iterations, b.iterations);
}

}  // namespace
