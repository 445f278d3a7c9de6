// Cramér-Rao bounds on closed-form geometries (engine/crlb).
#include <gtest/gtest.h>

#include <cmath>

#include "engine/estimation/crlb.hpp"

namespace seampos::engine::crlb {
namespace {

TEST(Crlb, FourAnchorsOnASquareFromTheCentreGiveSigma) {
    // Unit vectors at ±45°: HᵀH = Σ u uᵀ = 2I, so cov = σ²/2·I and RMSE = σ.
    const std::vector<Eigen::Vector3d> anchors{{10, 10, 0}, {-10, 10, 0}, {-10, -10, 0}, {10, -10, 0}};
    for (double sigma : {0.5, 3.0}) {
        const auto b = toa_bound(anchors, Eigen::Vector3d::Zero(), std::vector<double>(4, sigma));
        ASSERT_TRUE(b.bounded);
        EXPECT_NEAR(b.cov(0, 0), sigma * sigma / 2, 1e-12);
        EXPECT_NEAR(b.cov(1, 1), sigma * sigma / 2, 1e-12);
        EXPECT_NEAR(b.cov(0, 1), 0.0, 1e-12);
        EXPECT_NEAR(b.rmse_m, sigma, 1e-12);
        EXPECT_NEAR(b.horizontal_rmse_m, sigma, 1e-12);
    }
}

TEST(Crlb, WeightsFollowEachRangesSigma) {
    // Two orthogonal anchors: each axis is measured by one range alone.
    const std::vector<Eigen::Vector3d> anchors{{5, 0, 0}, {0, 7, 0}};
    const auto b = toa_bound(anchors, Eigen::Vector3d::Zero(), {1.0, 2.0});
    ASSERT_TRUE(b.bounded);
    EXPECT_NEAR(b.cov(0, 0), 1.0, 1e-12);
    EXPECT_NEAR(b.cov(1, 1), 4.0, 1e-12);
    EXPECT_NEAR(b.rmse_m, std::sqrt(5.0), 1e-12);
}

TEST(Crlb, CollinearAnchorsAlongTheirLineAreUnboundedNotNaN) {
    const std::vector<Eigen::Vector3d> anchors{{-20, 0, 0}, {10, 0, 0}, {30, 0, 0}};
    const auto b = toa_bound(anchors, Eigen::Vector3d::Zero(), std::vector<double>(3, 1.0));
    EXPECT_FALSE(b.bounded);
    EXPECT_TRUE(std::isinf(b.rmse_m));
    EXPECT_FALSE(std::isnan(b.rmse_m));
    EXPECT_FALSE(finite(b.rmse_m).has_value());
    // Moving off the line makes the same anchors informative again.
    EXPECT_TRUE(toa_bound(anchors, Eigen::Vector3d(0, 5, 0), std::vector<double>(3, 1.0)).bounded);
}

TEST(Crlb, TooFewMeasurementsOrUselessSigmasAreUnbounded) {
    const std::vector<Eigen::Vector3d> anchors{{10, 0, 0}, {0, 10, 0}, {-10, 0, 0}};
    // 2D position and a bias are three unknowns: three pseudoranges suffice, two do not.
    EXPECT_TRUE(pseudorange_bound(anchors, Eigen::Vector3d::Zero(), {1, 1, 1}, 2).bounded);
    EXPECT_FALSE(pseudorange_bound({anchors[0], anchors[1]}, Eigen::Vector3d::Zero(), {1, 1}, 2).bounded);
    // A non-positive σ carries no information: only two ranges remain for three unknowns.
    EXPECT_FALSE(pseudorange_bound(anchors, Eigen::Vector3d::Zero(), {1, 0.0, 1}, 2).bounded);
}

TEST(Crlb, PseudorangeBiasCostsAccuracyAgainstSynchronisedRanges) {
    // Square from the centre with a bias column: the bias column is orthogonal to the
    // position columns (Σ u = 0), so position bound equals the TOA one and σ_b = σ/2.
    const std::vector<Eigen::Vector3d> anchors{{10, 10, 0}, {-10, 10, 0}, {-10, -10, 0}, {10, -10, 0}};
    const auto b = pseudorange_bound(anchors, Eigen::Vector3d::Zero(), std::vector<double>(4, 2.0), 2);
    ASSERT_TRUE(b.bounded);
    EXPECT_NEAR(b.rmse_m, 2.0, 1e-12);
    EXPECT_NEAR(b.bias_sigma_m, 1.0, 1e-12);
    // Off-centre, the bias couples into position: the bound grows beyond TOA's.
    const Eigen::Vector3d p(6, 2, 0);
    const auto pr = pseudorange_bound(anchors, p, std::vector<double>(4, 2.0), 2);
    const auto toa = toa_bound(anchors, p, std::vector<double>(4, 2.0), 2);
    ASSERT_TRUE(pr.bounded && toa.bounded);
    EXPECT_GT(pr.rmse_m, toa.rmse_m);
}

TEST(Crlb, ACommonClockErrorLiesBetweenSynchronisedRangesAndAnUnknownBias) {
    // Off the centre, so a common error moves the fix (at the centre it cancels).
    const std::vector<Eigen::Vector3d> anchors{{10, 10, 0}, {-10, 10, 0}, {-10, -10, 0}, {10, -10, 0}};
    const Eigen::Vector3d p{4, -3, 0};
    const std::vector<double> sigma(4, 2.0);
    const std::vector<bool> all(4, true);
    const double toa = toa_bound(anchors, p, sigma).horizontal_rmse_m;
    const double free = pseudorange_bound(anchors, p, sigma, 2).horizontal_rmse_m;
    ASSERT_LT(toa, free);
    EXPECT_DOUBLE_EQ(common_error_bound(anchors, p, sigma, all, 0.0).horizontal_rmse_m, toa);
    EXPECT_NEAR(common_error_bound(anchors, p, sigma, all, 1e-3).horizontal_rmse_m, toa, 1e-6);
    EXPECT_NEAR(common_error_bound(anchors, p, sigma, all, 1e6).horizontal_rmse_m, free, 1e-6);
    double previous = toa;
    for (double common_m : {1.0, 5.0, 17.6, 100.0}) {
        const auto b = common_error_bound(anchors, p, sigma, all, common_m);
        ASSERT_TRUE(b.bounded);
        EXPECT_GT(b.horizontal_rmse_m, previous) << common_m;
        EXPECT_LT(b.horizontal_rmse_m, free) << common_m;
        EXPECT_LT(b.bias_sigma_m, common_m) << common_m;  // the ranges say something of it
        previous = b.horizontal_rmse_m;
    }
    // Rows outside the shared clock (FTM) do not see it: none shared is toa_bound.
    EXPECT_NEAR(common_error_bound(anchors, p, sigma, std::vector<bool>(4, false), 17.6).horizontal_rmse_m, toa, 1e-9);
}

TEST(Crlb, LineOfSightFollowsAzimuthFromNorthClockwise) {
    const Eigen::Vector3d east = line_of_sight_enu({90.0, 0.0});
    EXPECT_NEAR(east.x(), 1.0, 1e-12);
    EXPECT_NEAR(east.y(), 0.0, 1e-12);
    const Eigen::Vector3d up = line_of_sight_enu({123.0, 90.0});
    EXPECT_NEAR(up.z(), 1.0, 1e-12);
    EXPECT_NEAR(line_of_sight_enu({0.0, 30.0}).y(), std::cos(M_PI / 6), 1e-12);
}

TEST(Crlb, DopOfZenithPlusFourOnTheHorizonMatchesTheHandComputation) {
    // H rows: zenith [0,0,−1,1]; horizon at az 0/90/180/270: [−sin az, −cos az, 0, 1].
    // HᵀH = diag(2, 2) ⊕ [[1, −1], [−1, 5]]; the inverse block is ¼[[5, 1], [1, 1]].
    // HDOP = sqrt(½ + ½) = 1, VDOP = sqrt(5/4), TDOP = ½, PDOP = 1.5, GDOP = sqrt(2.5).
    const auto d = dop({{0, 90}, {0, 0}, {90, 0}, {180, 0}, {270, 0}});
    ASSERT_TRUE(d.bounded);
    EXPECT_NEAR(d.hdop, 1.0, 1e-12);
    EXPECT_NEAR(d.vdop, std::sqrt(1.25), 1e-12);
    EXPECT_NEAR(d.tdop, 0.5, 1e-12);
    EXPECT_NEAR(d.pdop, 1.5, 1e-12);
    EXPECT_NEAR(d.gdop, std::sqrt(2.5), 1e-12);
}

TEST(Crlb, DopNeedsFourSatellitesAndAnOpenSky) {
    EXPECT_FALSE(dop({{0, 45}, {120, 45}, {240, 45}}).bounded);
    // Four satellites at one azimuth and elevation: every row the same, singular.
    EXPECT_FALSE(dop({{10, 40}, {10, 40}, {10, 40}, {10, 40}}).bounded);
    const auto d = dop({{0, 45}, {120, 45}, {240, 45}, {0, 90}});
    EXPECT_TRUE(d.bounded);
    EXPECT_TRUE(std::isfinite(d.hdop));
}

}  // namespace
}  // namespace seampos::engine::crlb
