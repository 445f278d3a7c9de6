// The shared Kalman predict and gated Joseph update against closed forms.
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <cmath>
#include <limits>

#include "engine/estimation/kalman.hpp"

namespace seampos::engine {
namespace {

TEST(Kalman, PredictIsFPFtPlusQ) {
    Eigen::Vector2d x(10.0, 2.0);
    Eigen::Matrix2d p;
    p << 4.0, 1.0, 1.0, 9.0;
    Eigen::Matrix2d f;
    f << 1.0, 0.5, 0.0, 1.0;
    const Eigen::Matrix2d q = Eigen::Matrix2d::Identity() * 0.25;
    kalman_predict<2>(x, p, f, q);
    EXPECT_DOUBLE_EQ(x(0), 11.0);
    EXPECT_DOUBLE_EQ(x(1), 2.0);
    // [4 + 2·0.5·1 + 0.25·9, 1 + 0.5·9; ·, 9] + Q
    EXPECT_DOUBLE_EQ(p(0, 0), 4.0 + 1.0 + 2.25 + 0.25);
    EXPECT_DOUBLE_EQ(p(0, 1), 5.5);
    EXPECT_DOUBLE_EQ(p(1, 0), 5.5);
    EXPECT_DOUBLE_EQ(p(1, 1), 9.25);
}

// S = HPHᵀ + R = 6, K = PHᵀ/S, x⁺ = x + K·y, P⁺ = P − K·S·Kᵀ.
TEST(Kalman, ScalarUpdateEqualsTheClosedForm) {
    Eigen::Vector2d x(1.0, -2.0);
    Eigen::Matrix2d p;
    p << 4.0, 1.0, 1.0, 9.0;
    const Eigen::RowVector2d h(1.0, 0.0);
    const KalmanGate g = kalman_update<2>(x, p, h, 3.0, 2.0, 16.0);
    EXPECT_FALSE(g.rejected);
    EXPECT_NEAR(g.chi2, 9.0 / 6.0, 1e-15);
    EXPECT_NEAR(x(0), 1.0 + 4.0 / 6.0 * 3.0, 1e-12);
    EXPECT_NEAR(x(1), -2.0 + 1.0 / 6.0 * 3.0, 1e-12);
    EXPECT_NEAR(p(0, 0), 4.0 - 16.0 / 6.0, 1e-12);
    EXPECT_NEAR(p(0, 1), 1.0 - 4.0 / 6.0, 1e-12);
    EXPECT_NEAR(p(1, 1), 9.0 - 1.0 / 6.0, 1e-12);
    EXPECT_EQ(p(0, 1), p(1, 0));  // exactly symmetric
}

// Two measurements: the Joseph form equals the information form (P⁻¹ + HᵀR⁻¹H)⁻¹.
TEST(Kalman, VectorUpdateEqualsTheInformationForm) {
    Eigen::Vector3d x(0.0, 0.0, 0.0);
    Eigen::Matrix3d p;
    p << 5.0, 1.0, 0.5, 1.0, 4.0, -0.3, 0.5, -0.3, 2.0;
    Eigen::Matrix<double, 2, 3> h;
    h << 1.0, 0.0, 1.0, 0.0, 1.0, -1.0;
    const Eigen::Matrix2d r = Eigen::Vector2d(0.5, 0.8).asDiagonal();
    const Eigen::Matrix3d p0 = p;
    const Eigen::Vector2d y(1.0, -0.5);
    ASSERT_FALSE((kalman_update<3, 2>(x, p, h, y, r, 100.0).rejected));
    const Eigen::Matrix3d info = p0.ldlt().solve(Eigen::Matrix3d::Identity()) +
                                 h.transpose() * r.ldlt().solve(Eigen::Matrix2d::Identity()) * h;
    const Eigen::Matrix3d expected = info.ldlt().solve(Eigen::Matrix3d::Identity());
    EXPECT_LT((p - expected).cwiseAbs().maxCoeff(), 1e-12);
    const Eigen::Vector3d x_expected = expected * h.transpose() * r.ldlt().solve(y);
    EXPECT_LT((x - x_expected).cwiseAbs().maxCoeff(), 1e-12);
    EXPECT_EQ((p - p.transpose()).cwiseAbs().maxCoeff(), 0.0);
}

TEST(Kalman, GateRejectsAndLeavesTheStateUnchanged) {
    Eigen::Vector2d x(1.0, -2.0);
    Eigen::Matrix2d p;
    p << 4.0, 1.0, 1.0, 9.0;
    const Eigen::Vector2d x0 = x;
    const Eigen::Matrix2d p0 = p;
    const KalmanGate g = kalman_update<2>(x, p, Eigen::RowVector2d(1.0, 0.0), 12.0, 2.0, 16.0);
    EXPECT_TRUE(g.rejected);
    EXPECT_NEAR(g.chi2, 144.0 / 6.0, 1e-12);
    EXPECT_EQ(x, x0);
    EXPECT_EQ(p, p0);
    // Just inside the gate (χ² = 15.9) is used.
    EXPECT_FALSE(kalman_update<2>(x, p, Eigen::RowVector2d(1.0, 0.0), std::sqrt(15.9 * 6.0), 2.0, 16.0).rejected);
}

TEST(Kalman, NanInnovationIsRejected) {
    Eigen::Vector2d x(1.0, -2.0);
    Eigen::Matrix2d p = Eigen::Matrix2d::Identity();
    const double nan = std::numeric_limits<double>::quiet_NaN();
    EXPECT_TRUE(kalman_update<2>(x, p, Eigen::RowVector2d(1.0, 0.0), nan, 1.0, 16.0).rejected);
    EXPECT_TRUE(x.allFinite());
}

}  // namespace
}  // namespace seampos::engine
