#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include <Eigen/Cholesky>

#include "engine/core/fix.hpp"

using seampos::engine::error_figures;

TEST(ErrorFigures, CircularGaussianMatchesClosedForm) {
    // For a circular Gaussian, P(r < R) = 1 - exp(-R^2 / 2 sigma^2): R95 = sigma*sqrt(-2 ln 0.05).
    const double sigma = 3.0;
    Eigen::Matrix3d cov = Eigen::Matrix3d::Identity() * sigma * sigma;
    const auto f = error_figures(cov);
    EXPECT_NEAR(f.eph_m, sigma * std::sqrt(-2.0 * std::log(0.05)), 1e-4);
    EXPECT_NEAR(f.epx_m, 1.959964 * sigma, 1e-5);
    EXPECT_NEAR(f.epy_m, 1.959964 * sigma, 1e-5);
    EXPECT_NEAR(f.epv_m, 1.959964 * sigma, 1e-5);
}

TEST(ErrorFigures, ElongatedEllipseHoldsNinetyFivePercentByMonteCarlo) {
    Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
    cov(0, 0) = 9.0;   // sigma_e 3 m
    cov(1, 1) = 0.25;  // sigma_n 0.5 m
    cov(0, 1) = cov(1, 0) = 0.3;
    cov(2, 2) = 1.0;
    const double r95 = error_figures(cov).eph_m;

    const Eigen::Matrix2d l = cov.topLeftCorner<2, 2>().llt().matrixL();
    std::mt19937_64 rng(7);
    std::normal_distribution<double> n01;
    int inside = 0;
    constexpr int kDraws = 200000;
    for (int i = 0; i < kDraws; ++i) {
        const Eigen::Vector2d x = l * Eigen::Vector2d(n01(rng), n01(rng));
        inside += x.norm() <= r95 ? 1 : 0;
    }
    EXPECT_NEAR(static_cast<double>(inside) / kDraws, 0.95, 0.003);
}

TEST(ErrorFigures, ZeroCovarianceGivesZero) {
    const auto f = error_figures(Eigen::Matrix3d::Zero());
    EXPECT_EQ(f.eph_m, 0.0);
    EXPECT_EQ(f.epx_m, 0.0);
}

TEST(ErrorFigures, VeryElongatedEllipseStaysAccurate) {
    // 50:1 axes stress the quadrature: compare with the exact probability by Monte Carlo.
    Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
    cov(0, 0) = 0.01;   // sigma 0.1 m
    cov(1, 1) = 25.0;   // sigma 5 m
    cov(2, 2) = 1.0;
    const double r95 = error_figures(cov).eph_m;
    EXPECT_GT(r95, 1.959964 * 5.0);  // between the line and the circular bounds
    EXPECT_LT(r95, 2.4477 * 5.0);
    std::mt19937_64 rng(11);
    std::normal_distribution<double> n01;
    int inside = 0;
    constexpr int kDraws = 200000;
    for (int i = 0; i < kDraws; ++i) {
        const Eigen::Vector2d x(0.1 * n01(rng), 5.0 * n01(rng));
        inside += x.norm() <= r95 ? 1 : 0;
    }
    EXPECT_NEAR(static_cast<double>(inside) / kDraws, 0.95, 0.003);
}
