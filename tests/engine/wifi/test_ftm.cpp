// engine/ftm_locator and the FTM part of engine/wifi_chain (docs/wifi-ftm-engine.md).
#include <gtest/gtest.h>

#include <Eigen/Cholesky>

#include <cmath>
#include <cstdio>
#include <random>

#include "engine/wifi/ftm/ftm_locator.hpp"
#include "engine/wifi/chain.hpp"
#include "support/numerical_jacobian.hpp"

namespace seampos::engine {
namespace {

constexpr double kBiasM = 2.1;
constexpr double kRangeSigmaM = 0.2;
constexpr double kFixSigmaM = 1.0;

// A square walk of side 40 m around the origin, 1 m per step.
Eigen::Vector3d walk(int i) {
    const int s = i % 160;
    const double a = static_cast<double>(s % 40);
    switch (s / 40) {
        case 0: return {-20.0 + a, -20.0, 1.5};
        case 1: return {20.0, -20.0 + a, 1.5};
        case 2: return {20.0 - a, 20.0, 1.5};
        default: return {-20.0, 20.0 - a, 1.5};
    }
}

// Ranges from the true positions, a reference every 4 s (4 m of walk); the
// reference fixes carry the fix error, independent between fixes, or
// Gauss-Markov over fix_tau_s as a GNSS receiver's are.
std::vector<FtmReference> synthetic(std::mt19937_64& rng, const Eigen::Vector3d& ap, int n,
                                    Eigen::Vector3d (*path)(int), double outlier_m = 0.0, double fix_tau_s = 0.0) {
    std::normal_distribution<double> z(0.0, 1.0);
    std::vector<FtmReference> refs;
    const double a = fix_tau_s > 0.0 ? std::exp(-4.0 / fix_tau_s) : 0.0;
    Eigen::Vector2d fix_z(z(rng), z(rng));
    for (int i = 0; i < n; ++i) {
        const Eigen::Vector3d truth = path(i * 4);
        if (i > 0) fix_z = a * fix_z + std::sqrt(1.0 - a * a) * Eigen::Vector2d(z(rng), z(rng));
        FtmReference r;
        r.device = "d1";
        r.epoch_utc = hal::utc_from_ns(static_cast<std::int64_t>(i) * 4'000'000'000);
        r.rx_enu_m = truth + Eigen::Vector3d(kFixSigmaM * fix_z.x(), kFixSigmaM * fix_z.y(), 0.0);
        r.rx_cov_enu_m2 = Eigen::Vector3d(kFixSigmaM * kFixSigmaM, kFixSigmaM * kFixSigmaM, 4.0).asDiagonal();
        const double range = (truth - ap).norm() + kBiasM + kRangeSigmaM * z(rng) + (i == 5 ? outlier_m : 0.0);
        r.ranges.push_back({hal::utc_from_ns(i), range, kRangeSigmaM * kRangeSigmaM, Eigen::Vector3d::Zero()});
        refs.push_back(r);
    }
    return refs;
}

const Eigen::Vector3d kAp(6.0, -4.0, 1.5);  // at the references' height (assumed_up_m = 0)

TEST(FtmModel, JacobianMatchesNumericalDerivative) {
    Eigen::VectorXd x(4);
    x << 3.0, -7.0, 1.9, 2.4;
    const Eigen::Vector3d rx(-12.0, 5.0, 1.5);
    for (int k = 0; k < 2; ++k) {
        const Eigen::RowVectorXd j = ftm_model::jacobian(x, 3.0, rx, k);
        const Eigen::MatrixXd num = test::numerical_jacobian(
            [&](const Eigen::VectorXd& s) { return ftm_model::range(s, 3.0, rx, k); }, x, 1e-6);
        for (int c = 0; c < 4; ++c) EXPECT_NEAR(j(c), num(0, c), 1e-6) << "k " << k << " column " << c;
    }
}

TEST(FtmLocator, RecoversApAndBiasWithinCovariance) {
    std::mt19937_64 rng(7);
    const FtmApSolution s = solve_ftm_ap(synthetic(rng, kAp, 40, walk), FtmLocatorConfig{});
    ASSERT_TRUE(s.valid);
    EXPECT_TRUE(s.located);
    const Eigen::Vector2d e = (s.ap_enu_m - kAp).head<2>();
    EXPECT_LT(e.norm(), 3.5 * std::sqrt(s.cov_enu_m2.topLeftCorner<2, 2>().trace()));
    const auto b = s.bias_of("d1");
    ASSERT_TRUE(b.has_value());
    EXPECT_LT(std::abs(b->first - kBiasM), 3.5 * b->second);
    EXPECT_LT(b->second, 1.0);  // the data, not the 3 m prior, determines it
    EXPECT_FALSE(s.bias_of("nobody").has_value());
}

// Mean NEES of [east, north, β] over 60 seeded trials of 30 references.
double mean_nees(double fix_tau_s, double model_tau_s) {
    FtmLocatorConfig config;
    config.fix_error_correlation_s = model_tau_s;
    double nees = 0.0;
    constexpr int kTrials = 60;
    for (int t = 0; t < kTrials; ++t) {
        std::mt19937_64 rng(100 + static_cast<unsigned>(t));
        const FtmApSolution s = solve_ftm_ap(synthetic(rng, kAp, 30, walk, 0.0, fix_tau_s), config);
        EXPECT_TRUE(s.valid);
        Eigen::Vector3d e;
        e << (s.ap_enu_m - kAp).head<2>(), s.bias_m(0) - kBiasM;
        Eigen::Matrix3d p;
        p << s.cov_state.topLeftCorner<3, 3>();
        nees += e.dot(p.ldlt().solve(e));
    }
    return nees / kTrials;
}

TEST(FtmLocator, NeesOverSeededTrialsIsConsistent) {
    // Independent fix errors, modelled as such. 3 states: mean NEES 3; the
    // 95% band of a 60-trial mean is about [2.4, 3.7].
    const double nees = mean_nees(0.0, 0.0);
    EXPECT_GT(nees, 2.0);
    EXPECT_LT(nees, 4.2);
}

// Fix errors Gauss-Markov over 20 s, references 4 s apart: taken as
// independent they look like fresh looks at the fix error and the solution
// is overconfident; counted once per correlation time it is not.
TEST(FtmLocator, CorrelatedFixErrorsAreNotCountedAsIndependent) {
    const double as_independent = mean_nees(20.0, 0.0);
    const double correlated = mean_nees(20.0, 20.0);
    const double on_independent = mean_nees(0.0, 20.0);
    std::printf("FTM NEES: correlated fixes as independent %.2f, with tau 20 s %.2f; independent fixes with tau 20 s %.2f\n",
                as_independent, correlated, on_independent);
    EXPECT_GT(as_independent, 5.0);
    EXPECT_GT(correlated, 1.5);
    EXPECT_LT(correlated, 4.2);
    EXPECT_LT(on_independent, correlated);  // conservative when the errors are in fact independent
}

TEST(FtmLocator, OutlierIsRejectedAndCounted) {
    std::mt19937_64 rng(11);
    const FtmApSolution clean = solve_ftm_ap(synthetic(rng, kAp, 40, walk), FtmLocatorConfig{});
    std::mt19937_64 rng2(11);
    const FtmApSolution s = solve_ftm_ap(synthetic(rng2, kAp, 40, walk, 40.0), FtmLocatorConfig{});
    ASSERT_TRUE(s.valid && clean.valid);
    EXPECT_GE(s.outlier_count, 1U);
    EXPECT_LT((s.ap_enu_m - clean.ap_enu_m).head<2>().norm(), 0.5);
    FtmLocatorConfig plain;
    plain.robust.cauchy_c = 1e9;  // effectively least squares
    plain.robust.huber_k = 1e9;
    std::mt19937_64 rng3(11);
    const FtmApSolution ls = solve_ftm_ap(synthetic(rng3, kAp, 40, walk, 40.0), plain);
    EXPECT_GT((ls.ap_enu_m - clean.ap_enu_m).head<2>().norm(), (s.ap_enu_m - clean.ap_enu_m).head<2>().norm());
}

Eigen::Vector3d straight(int i) { return {-40.0 + 0.5 * i, -10.0, 1.5}; }

TEST(FtmLocator, StraightWalkIsNotLocatedButValid) {
    std::mt19937_64 rng(3);
    const FtmApSolution s = solve_ftm_ap(synthetic(rng, kAp, 40, straight), FtmLocatorConfig{});
    ASSERT_TRUE(s.valid);
    EXPECT_TRUE(s.ambiguous);
    EXPECT_FALSE(s.located);
    EXPECT_TRUE(std::isfinite(s.mirror_cost));
}

TEST(FtmLocator, ReferencesStayBoundedAndBoundIsFinite) {
    FtmLocatorConfig c;
    c.max_references = 10;
    FtmLocator loc(c);
    std::mt19937_64 rng(5);
    const auto refs = synthetic(rng, kAp, 400, walk);
    for (std::size_t i = 0; i < refs.size(); ++i) {
        const auto& r = refs[i];
        loc.add({"d1", r.epoch_utc, r.ranges[0].range_m, r.ranges[0].range_var_m2, r.rx_enu_m, r.rx_cov_enu_m2,
                 r.epoch_utc, Eigen::Vector3d::Zero()});
        if (i % 20 == 19) loc.solve_pending();
    }
    EXPECT_EQ(loc.references().size(), 10U);
    EXPECT_GT(loc.counters().references_replaced + loc.counters().references_declined, 300U);
    const FtmApSolution& s = loc.solve_pending();
    ASSERT_TRUE(s.valid);
    const auto bound = loc.position_bound_m(kAp);
    ASSERT_TRUE(bound.has_value());
    EXPECT_GT(*bound, 0.0);
    EXPECT_LT((s.ap_enu_m - kAp).head<2>().norm(), 4.0 * *bound);
}

// ---- WifiChain end to end (synthetic measurements, 4 APs, GNSS then none) ----

ClockMapping identity_mapping() {
    ClockMapping m;
    m.quality = TimeQuality::Pps;
    m.offset_ns = 1'400'000'000'000'000'000;  // UTC = monotonic + offset
    return m;
}

TEST(WifiChainFtm, LocatesApsAndPositionsWhenGnssStops) {
    WifiChain chain;
    const LocalFrame frame({52.0, -1.0, 100.0});
    const ClockMapping map = identity_mapping();
    const std::vector<Eigen::Vector3d> aps{{-10, -10, 3}, {12, -9, 3}, {11, 13, 3}, {-9, 12, 3}};
    std::mt19937_64 rng(21);
    std::normal_distribution<double> z(0.0, 1.0);
    double err2 = 0.0;
    int wifi_fixes = 0;
    for (int s = 0; s < 400; ++s) {
        const Eigen::Vector3d truth = walk(s);
        const std::int64_t t_mono = (s + 1) * 1'000'000'000LL;
        const bool gnss = s < 320;  // the last 80 s: no GNSS
        for (std::size_t a = 0; a < aps.size(); ++a) {
            hal::WifiRange r;
            r.device = "d1";
            r.t = hal::mono_from_ns(t_mono + 100'000'000 + 25'000'000 * static_cast<std::int64_t>(a));
            r.bssid = hal::MacAddress{2, 0, 0, 0, 0, static_cast<std::uint8_t>(a + 1)};
            r.range_m = (truth - aps[a]).norm() + 1.8 + 0.2 * static_cast<double>(a) + kRangeSigmaM * z(rng);
            r.range_var_m2 = kRangeSigmaM * kRangeSigmaM;
            const WifiOutput out = chain.on_range(r, map);
            if (out.fix && !gnss) {
                ++wifi_fixes;
                err2 += (out.fix->enu_m - truth).head<2>().squaredNorm();
                EXPECT_EQ(out.fix->source, FixSource::Wifi);
            }
        }
        if (!gnss) continue;
        Fix f;
        f.device = "d1";
        f.t_mono = hal::mono_from_ns(t_mono + 1'000'000'000LL);
        f.t_utc = map.to_utc(f.t_mono);
        f.source = FixSource::Gnss;
        f.enu_m = walk(s + 1) + Eigen::Vector3d(kFixSigmaM * z(rng), kFixSigmaM * z(rng), 0.0);
        f.cov_enu_m2 = Eigen::Vector3d(1.0, 1.0, 4.0).asDiagonal();
        chain.on_gnss_fix(f, frame);
    }
    for (std::size_t a = 0; a < aps.size(); ++a) {
        const ApRecord& rec = chain.aps().at(hal::MacAddress{2, 0, 0, 0, 0, static_cast<std::uint8_t>(a + 1)});
        ASSERT_TRUE(rec.location.valid) << a;
        EXPECT_EQ(rec.location_source, ApLocationSource::Ftm);
        ASSERT_TRUE(rec.ftm.has_value());
        EXPECT_LT((rec.location.ap_enu_m - aps[a]).head<2>().norm(), 2.0) << a;
        EXPECT_EQ(rec.location.pseudorange_count, 0U);
    }
    EXPECT_GT(chain.ftm_counters().paired, 1000U);
    EXPECT_EQ(chain.ftm_counters().aps_located, 4U);
    EXPECT_GE(wifi_fixes, 70);
    ASSERT_GT(wifi_fixes, 0);
    EXPECT_LT(std::sqrt(err2 / wifi_fixes), 2.0);
}

TEST(WifiChainFtm, ThesisTestsTurnFtmOffAndRejectsBadRanges) {
    EXPECT_FALSE(waploc_thesis_test(2).ftm.enabled);
    WifiChain chain;
    hal::WifiRange r;
    r.device = "d1";
    r.range_m = std::nan("");
    chain.on_range(r, identity_mapping());
    r.range_m = 10.0;
    chain.on_range(r, std::nullopt);
    r.range_var_m2 = 100.0;  // 10 m spread
    chain.on_range(r, identity_mapping());
    EXPECT_EQ(chain.ftm_counters().rejected, 3U);
    EXPECT_EQ(chain.ftm_counters().ranges_used, 0U);
}

}  // namespace
}  // namespace seampos::engine
