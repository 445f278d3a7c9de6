// The clock filter's models: analytic Jacobians against numerical ones, and the
// process noise against a Monte-Carlo run of the continuous noise model.
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <Eigen/LU>
#include <cmath>
#include <numbers>
#include <random>

#include "engine/time/clock_mapper.hpp"
#include "support/numerical_jacobian.hpp"

namespace seampos::engine {
namespace {

constexpr double kStep = 1e-3;

TEST(ClockModel, TransitionJacobianMatchesNumerical) {
    const Eigen::Vector2d x{12345.678, -48'000.5};
    for (const double dt_s : {0.0, 0.25, 1.0, 37.5, -2.0}) {
        const Eigen::MatrixXd numeric = test::numerical_jacobian(
            [&](const Eigen::Vector2d& s) { return clock_model::transition(s, dt_s); }, x, kStep);
        const Eigen::Matrix2d analytic = clock_model::transition_jacobian(dt_s);
        EXPECT_LT((numeric - analytic).cwiseAbs().maxCoeff(), 1e-6) << "dt " << dt_s;
        // And the transition is what the Jacobian says (it is linear).
        EXPECT_NEAR(clock_model::transition(x, dt_s)(0), x(0) + x(1) * dt_s, 1e-9);
    }
}

TEST(ClockModel, MeasurementJacobianMatchesNumerical) {
    const Eigen::Vector2d x{-987.25, 51'000.0};
    const Eigen::MatrixXd numeric =
        test::numerical_jacobian([](const Eigen::Vector2d& s) { return clock_model::measurement(s); }, x, kStep);
    ASSERT_EQ(numeric.rows(), 1);
    EXPECT_LT((numeric - Eigen::MatrixXd(clock_model::measurement_jacobian())).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(ClockModel, ProcessNoiseIsSymmetricPositiveAndGrows) {
    const ClockNoise noise;
    Eigen::Matrix2d prev = Eigen::Matrix2d::Zero();
    for (const double dt_s : {0.1, 1.0, 10.0, 100.0, 1000.0}) {
        const Eigen::Matrix2d q = clock_model::process_noise(dt_s, noise);
        EXPECT_DOUBLE_EQ(q(0, 1), q(1, 0));
        EXPECT_GT(q.determinant(), 0.0) << dt_s;
        EXPECT_GT(q(0, 0), prev(0, 0));
        EXPECT_GT(q(1, 1), prev(1, 1));
        prev = q;
    }
    EXPECT_EQ(clock_model::process_noise(0.0, noise), Eigen::Matrix2d::Zero());
}

// Integrates white FM (phase diffusion h0/2) and random-walk FM (frequency
// diffusion 2π²h_-2) in fine steps; the sample covariance must match Q(τ).
TEST(ClockModel, ProcessNoiseMatchesSimulatedOscillator) {
    ClockNoise noise;
    noise.h0 = 1e-18;
    noise.h_m2 = 1e-19;
    const double tau_s = 50.0;
    const int substeps = 200;
    const int runs = 4000;
    const double h = tau_s / substeps;
    const double q1 = noise.h0 / 2.0;
    const double q2 = 2.0 * std::numbers::pi * std::numbers::pi * noise.h_m2;
    std::mt19937_64 rng(7);
    std::normal_distribution<double> n01(0.0, 1.0);
    Eigen::Matrix2d sum = Eigen::Matrix2d::Zero();
    for (int r = 0; r < runs; ++r) {
        double x_ns = 0.0;
        double y_ppb = 0.0;
        for (int i = 0; i < substeps; ++i) {
            // Exact discretisation of the frequency walk within the substep.
            const double dy = std::sqrt(q2 * h) * 1e9 * n01(rng);
            const double dy_inner = std::sqrt(q2 * h / 12.0) * 1e9 * n01(rng);
            x_ns += y_ppb * h + (0.5 * dy + dy_inner) * h + std::sqrt(q1 * h) * 1e9 * n01(rng);
            y_ppb += dy;
        }
        const Eigen::Vector2d v{x_ns, y_ppb};
        sum += v * v.transpose();
    }
    const Eigen::Matrix2d sample = sum / runs;
    const Eigen::Matrix2d q = clock_model::process_noise(tau_s, noise);
    for (int i = 0; i < 2; ++i) {
        for (int j = 0; j < 2; ++j) {
            EXPECT_NEAR(sample(i, j) / q(i, j), 1.0, 0.1) << i << "," << j;
        }
    }
}

}  // namespace
}  // namespace seampos::engine
