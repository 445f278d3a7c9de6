// The safe covariance inverse and the Cholesky factor.
#include <gtest/gtest.h>

#include "engine/estimation/covariance.hpp"

namespace seampos::engine {
namespace {

TEST(Covariance, InvertsARegularInformationMatrix) {
    Eigen::Matrix2d info;
    info << 4.0, 2.0, 2.0, 3.0;  // det 8
    const auto cov = covariance_from_information(info);
    ASSERT_TRUE(cov.has_value());
    Eigen::Matrix2d expected;
    expected << 3.0 / 8.0, -2.0 / 8.0, -2.0 / 8.0, 4.0 / 8.0;
    EXPECT_LT((*cov - expected).cwiseAbs().maxCoeff(), 1e-15);
}

TEST(Covariance, RejectsASingularMatrix) {
    Eigen::Matrix2d info;
    info << 1.0, 1.0, 1.0, 1.0;
    EXPECT_FALSE(covariance_from_information(info).has_value());
    EXPECT_FALSE(covariance_from_information(Eigen::Matrix3d::Zero().eval()).has_value());
}

// A direction known 1e13 times worse than another is not determined.
TEST(Covariance, RejectsAPivotBelowTheRatio) {
    Eigen::MatrixXd info = Eigen::MatrixXd::Identity(3, 3);
    info(2, 2) = 1e-13;
    EXPECT_FALSE(covariance_from_information(info).has_value());
    info(2, 2) = 1e-11;
    const auto cov = covariance_from_information(info);
    ASSERT_TRUE(cov.has_value());
    EXPECT_NEAR((*cov)(2, 2), 1e11, 1e-3);
}

TEST(Covariance, InformationFromCovarianceIsTheInverse) {
    Eigen::Matrix3d cov;
    cov << 2.0, 0.5, 0.0, 0.5, 1.0, 0.2, 0.0, 0.2, 3.0;
    const Eigen::Matrix3d info = information_from_covariance(cov);
    EXPECT_LT((info * cov - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff(), 1e-14);
}

TEST(Covariance, CholeskyFactorReproducesTheCovariance) {
    Eigen::Matrix3d cov;
    cov << 4.0, 1.0, 0.5, 1.0, 2.0, 0.3, 0.5, 0.3, 1.0;
    const Eigen::Matrix3d l = covariance_chol(cov);
    EXPECT_LT((l * l.transpose() - cov).cwiseAbs().maxCoeff(), 1e-14);
    EXPECT_EQ(l(0, 1), 0.0);  // lower triangular
}

TEST(Covariance, CholeskyFallsBackToTheDiagonal) {
    Eigen::Matrix3d cov;
    cov << 4.0, 5.0, 0.0, 5.0, 1.0, 0.0, 0.0, 0.0, 9.0;  // not positive definite
    const Eigen::Matrix3d l = covariance_chol(cov);
    EXPECT_EQ(l, Eigen::Vector3d(2.0, 1.0, 3.0).asDiagonal().toDenseMatrix());
}

}  // namespace
}  // namespace seampos::engine
