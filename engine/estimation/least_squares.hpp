// One Levenberg-Marquardt for every weighted robust least-squares solve in the
// engine (beacon pseudoranges, FTM ranges, device positioning; SILS to come).
//
// A problem supplies its state and matrix types and two functions of the state
// x under a robust loss: cost(x, loss), the robust cost (plus any prior), and
// normal(x, loss, a, g), the IRLS normal equations a = JᵀWJ (+ prior
// information) and g = JᵀW·r (+ prior pull), r = z − h(x), so a·δ = g is the
// Gauss-Newton step. Sizes may be fixed, dynamic or dynamic with a fixed maximum.
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <concepts>
#include <optional>

#include "engine/estimation/covariance.hpp"
#include "engine/estimation/robust.hpp"

namespace seampos::engine {

template <typename P>
concept LeastSquaresProblem = requires(const P& pb, const typename P::Vec& x, RobustLoss loss,
                                       typename P::Mat& a, typename P::Vec& g) {
    { pb.cost(x, loss) } -> std::convertible_to<double>;
    pb.normal(x, loss, a, g);
};

struct LmOptions {
    int max_iterations = 50;
    // Converged once a step's first `converge_dims` entries (the position)
    // move less than this (their unit: m for a position).
    double tolerance = 1e-3;
    int converge_dims = 2;
};

struct LmResult {
    int iterations = 0;      // accepted or not, over every stage
    bool converged = false;  // of the last stage: the step fell below tolerance, or no descent was left
};

namespace lm_detail {

inline constexpr double kInitialLambda = 1e-3;
inline constexpr double kMinLambda = 1e-12;
inline constexpr double kMaxLambda = 1e12;
// Marquardt's scaling damps by the diagonal; a column without information
// still gets this much, so the damped matrix stays regular.
inline constexpr double kMinDiagonal = 1e-12;

// ‖v's first n entries‖, summed in order (as Eigen's fixed-size head<n>().norm();
// a dynamic head of a fixed-size vector draws GCC 12's false -Warray-bounds).
template <typename Vec>
double head_norm(const Vec& v, int n) {
    double sum2 = 0.0;
    for (Eigen::Index i = 0; i < n; ++i) sum2 += v(i) * v(i);
    return std::sqrt(sum2);
}

// One iteration: the damped step (a + λ·diag(a))·δ = g, λ raised tenfold
// until the cost does not rise, lowered tenfold after. False when no step
// descends (λ past its ceiling, or a step not finite).
template <LeastSquaresProblem P>
bool descend(const P& pb, RobustLoss loss, const LmOptions& options, double& lambda, typename P::Vec& x,
             bool& converged) {
    using Vec = typename P::Vec;
    using Mat = typename P::Mat;
    Mat a;
    Vec g;
    pb.normal(x, loss, a, g);
    const double c0 = pb.cost(x, loss);
    while (lambda < kMaxLambda) {
        Mat damped = a;
        damped.diagonal() += lambda * a.diagonal().cwiseMax(kMinDiagonal);
        const Vec step = damped.ldlt().solve(g);
        if (!step.allFinite()) return false;
        const Vec xn = x + step;
        if (pb.cost(xn, loss) <= c0) {
            x = xn;
            lambda = std::max(lambda / 10.0, kMinLambda);
            converged = head_norm(step, options.converge_dims) < options.tolerance;
            return true;
        }
        lambda *= 10.0;
    }
    return false;
}

}  // namespace lm_detail

// Levenberg-Marquardt with Marquardt's diagonal scaling on one loss, from x.
template <LeastSquaresProblem P>
LmResult levenberg_marquardt(const P& pb, RobustLoss loss, typename P::Vec& x, const LmOptions& options) {
    LmResult out;
    double lambda = lm_detail::kInitialLambda;
    for (; out.iterations < options.max_iterations && !out.converged; ++out.iterations) {
        // No descent left: at a minimum to machine precision.
        if (!lm_detail::descend(pb, loss, options, lambda, x, out.converged)) out.converged = true;
    }
    return out;
}

// The stages a robust loss is solved in: a redescending loss (Cauchy) has
// spurious minima near a bad start, so the convex Huber loss runs first and
// Cauchy only from its solution, where the outliers already stand out.
struct LmStages {
    RobustLoss stage[2] = {RobustLoss::None, RobustLoss::None};
    int count = 1;
};
LmStages robust_stages(RobustLoss loss);

// Levenberg-Marquardt through robust_stages(loss); iterations add up.
template <LeastSquaresProblem P>
LmResult robust_levenberg_marquardt(const P& pb, RobustLoss loss, typename P::Vec& x, const LmOptions& options) {
    const LmStages stages = robust_stages(loss);
    LmResult out;
    for (int i = 0; i < stages.count; ++i) {
        const LmResult r = levenberg_marquardt(pb, stages.stage[i], x, options);
        out.iterations += r.iterations;
        out.converged = r.converged;
    }
    return out;
}

// The estimate's covariance at x: the normal matrix's inverse under `loss`
// (its final IRLS weights); none where the data leave a direction undetermined.
template <LeastSquaresProblem P>
std::optional<typename P::Mat> solution_covariance(const P& pb, const typename P::Vec& x, RobustLoss loss) {
    typename P::Mat a;
    typename P::Vec g;
    pb.normal(x, loss, a, g);
    return covariance_from_information(a);
}

}  // namespace seampos::engine
