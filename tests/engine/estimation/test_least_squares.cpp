// The shared Levenberg-Marquardt on a problem with a known answer: a position
// and a range bias from pseudoranges to four anchors.
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <cmath>
#include <vector>

#include "engine/estimation/geometry.hpp"
#include "engine/estimation/least_squares.hpp"

namespace seampos::engine {
namespace {

// x = [east, north, bias] (m); z_i = ‖a_i − p‖ + bias, σ each.
struct PseudorangeProblem {
    using Vec = Eigen::Vector3d;
    using Mat = Eigen::Matrix3d;
    std::vector<Eigen::Vector3d> anchors_m;
    std::vector<double> z_m;
    double sigma_m = 0.5;
    RobustTuning tuning;

    Eigen::RowVector3d jacobian(const Vec& x, std::size_t i) const {
        const Eigen::Vector3d u = unit_from(Eigen::Vector3d(x(0), x(1), 0.0), anchors_m[i]);
        return {-u(0), -u(1), 1.0};
    }
    double residual(const Vec& x, std::size_t i) const {
        return z_m[i] - (anchors_m[i] - Eigen::Vector3d(x(0), x(1), 0.0)).norm() - x(2);
    }
    double cost(const Vec& x, RobustLoss loss) const {
        double sum = 0.0;
        for (std::size_t i = 0; i < z_m.size(); ++i) sum += robust_rho(loss, residual(x, i) / sigma_m, tuning);
        return sum;
    }
    void normal(const Vec& x, RobustLoss loss, Mat& a, Vec& g) const {
        a.setZero();
        g.setZero();
        for (std::size_t i = 0; i < z_m.size(); ++i) {
            const double r = residual(x, i);
            const double w = robust_weight(loss, r / sigma_m, tuning) / (sigma_m * sigma_m);
            const Eigen::RowVector3d j = jacobian(x, i);
            a += w * j.transpose() * j;
            g += w * j.transpose() * r;
        }
    }
};

const Eigen::Vector3d kTruth(7.0, -3.0, 12.0);  // east, north, bias

PseudorangeProblem exact_problem() {
    PseudorangeProblem pb;
    pb.anchors_m = {{-30.0, -30.0, 0.0}, {40.0, -25.0, 0.0}, {35.0, 30.0, 0.0}, {-25.0, 35.0, 0.0}, {0.0, 50.0, 0.0}};
    for (const auto& a : pb.anchors_m) pb.z_m.push_back((a - Eigen::Vector3d(kTruth(0), kTruth(1), 0.0)).norm() + kTruth(2));
    return pb;
}

TEST(LevenbergMarquardt, ConvergesOnExactPseudoranges) {
    const PseudorangeProblem pb = exact_problem();
    Eigen::Vector3d x(-10.0, 20.0, 0.0);
    const LmResult r = levenberg_marquardt(pb, RobustLoss::None, x, {50, 1e-9, 2});
    EXPECT_TRUE(r.converged);
    EXPECT_GT(r.iterations, 1);
    EXPECT_LT(r.iterations, 50);
    EXPECT_LT((x - kTruth).norm(), 1e-6);
}

TEST(LevenbergMarquardt, StopsAtTheIterationLimit) {
    const PseudorangeProblem pb = exact_problem();
    Eigen::Vector3d x(-10.0, 20.0, 0.0);
    const LmResult r = levenberg_marquardt(pb, RobustLoss::None, x, {1, 1e-9, 2});
    EXPECT_EQ(r.iterations, 1);
    EXPECT_FALSE(r.converged);
}

// At the solution the covariance is (JᵀWJ)⁻¹ of the model at the truth.
TEST(LevenbergMarquardt, ReportsTheCovarianceAtTheSolution) {
    const PseudorangeProblem pb = exact_problem();
    Eigen::Vector3d x(-10.0, 20.0, 0.0);
    levenberg_marquardt(pb, RobustLoss::None, x, {50, 1e-9, 2});
    const auto cov = solution_covariance(pb, x, RobustLoss::None);
    ASSERT_TRUE(cov.has_value());
    Eigen::Matrix3d info = Eigen::Matrix3d::Zero();
    for (std::size_t i = 0; i < pb.anchors_m.size(); ++i) {
        const Eigen::Vector3d d = pb.anchors_m[i] - Eigen::Vector3d(kTruth(0), kTruth(1), 0.0);
        const Eigen::RowVector3d j(-d(0) / d.norm(), -d(1) / d.norm(), 1.0);
        info += j.transpose() * j / (pb.sigma_m * pb.sigma_m);
    }
    const Eigen::Matrix3d expected = info.ldlt().solve(Eigen::Matrix3d::Identity());
    EXPECT_LT((*cov - expected).cwiseAbs().maxCoeff(), 1e-9);
    EXPECT_GT((*cov)(0, 0), 0.0);
}

// Collinear anchors on the east axis seen from that axis leave north undetermined.
TEST(LevenbergMarquardt, NoCovarianceWhereTheDataLeaveADirectionOpen) {
    PseudorangeProblem pb;
    pb.anchors_m = {{-20.0, 0.0, 0.0}, {10.0, 0.0, 0.0}, {30.0, 0.0, 0.0}};
    pb.z_m = {25.0, 5.0, 25.0};
    const Eigen::Vector3d on_axis(5.0, 0.0, 0.0);
    EXPECT_FALSE(solution_covariance(pb, on_axis, RobustLoss::None).has_value());
}

// One pseudorange 40σ off: plain least squares is pulled away, the Huber-then-
// Cauchy staging is not.
TEST(LevenbergMarquardt, RobustStagingRejectsAnOutlier) {
    PseudorangeProblem pb = exact_problem();
    pb.z_m[2] += 20.0;
    Eigen::Vector3d plain(-10.0, 20.0, 0.0);
    levenberg_marquardt(pb, RobustLoss::None, plain, {50, 1e-9, 2});
    Eigen::Vector3d robust(-10.0, 20.0, 0.0);
    const LmResult r = robust_levenberg_marquardt(pb, RobustLoss::Cauchy, robust, {50, 1e-9, 2});
    EXPECT_TRUE(r.converged);
    EXPECT_GT((plain - kTruth).head<2>().norm(), 1.0);
    EXPECT_LT((robust - kTruth).head<2>().norm(), 0.5);
}

TEST(LevenbergMarquardt, RobustStagesRunHuberBeforeCauchy) {
    const LmStages none = robust_stages(RobustLoss::None);
    EXPECT_EQ(none.count, 1);
    EXPECT_EQ(none.stage[0], RobustLoss::None);
    const LmStages huber = robust_stages(RobustLoss::Huber);
    EXPECT_EQ(huber.count, 1);
    EXPECT_EQ(huber.stage[0], RobustLoss::Huber);
    const LmStages cauchy = robust_stages(RobustLoss::Cauchy);
    ASSERT_EQ(cauchy.count, 2);
    EXPECT_EQ(cauchy.stage[0], RobustLoss::Huber);
    EXPECT_EQ(cauchy.stage[1], RobustLoss::Cauchy);
}

}  // namespace
}  // namespace seampos::engine
