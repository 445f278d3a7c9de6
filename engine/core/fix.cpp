#include "engine/core/fix.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <numbers>

namespace seampos::engine {

const char* to_string(FixSource s) {
    switch (s) {
        case FixSource::Gnss: return "gnss";
        case FixSource::Wifi: return "wifi";
        case FixSource::Sils: return "sils";
        case FixSource::SilsAp: return "sils+ap";
        case FixSource::Unils: return "unils";
    }
    return "unknown";
}

namespace {

constexpr double kZ95TwoSided = 1.959963984540054;  // per-axis 95% quantile
constexpr double kTargetProbability = 0.95;

// P(|x| <= r) for x ~ N(0, diag(var_a, var_b)). Integrates, over the first axis,
// the probability that the second lies within the circle's chord; x = r sin(phi)
// removes the square-root kink at the chord ends so Simpson's rule converges
// fast, and the integrand's symmetry in phi halves the work.
double probability_inside_circle(double r, double sigma_a, double sigma_b) {
    constexpr int kIntervals = 128;  // even, over [0, pi/2]
    const double h = (std::numbers::pi / 2.0) / kIntervals;
    double sum = 0.0;
    for (int i = 0; i <= kIntervals; ++i) {
        const double phi = h * i;
        const double x = r * std::sin(phi);
        const double chord = r * std::cos(phi);
        const double density = std::exp(-0.5 * (x / sigma_a) * (x / sigma_a)) /
                               (sigma_a * std::sqrt(2.0 * std::numbers::pi));
        const double inside = std::erf(chord / (sigma_b * std::numbers::sqrt2));
        const double weight = (i == 0 || i == kIntervals) ? 1.0 : (i % 2 == 1 ? 4.0 : 2.0);
        sum += weight * density * inside * chord;
    }
    return 2.0 * sum * h / 3.0;
}

// Radius holding 95% of a 2D Gaussian with the given axis sigmas (exact, not the
// circular approximation, so elongated GST ellipses are reported honestly).
// Secant iteration from the circular and the larger-axis line bounds: a handful
// of integrations per fix, since this runs for every published fix.
double horizontal_radius_95(double sigma_a, double sigma_b) {
    const double big = std::max(sigma_a, sigma_b);
    const double small = std::min(sigma_a, sigma_b);
    if (big <= 0.0) return 0.0;
    if (small < 1e-6 * big) return kZ95TwoSided * big;  // degenerate: a line
    const double circular = std::sqrt(-2.0 * std::log(1.0 - kTargetProbability));
    double r0 = kZ95TwoSided * big;  // the answer lies between these two radii
    double r1 = circular * big;
    double f0 = probability_inside_circle(r0, big, small) - kTargetProbability;
    double f1 = probability_inside_circle(r1, big, small) - kTargetProbability;
    for (int i = 0; i < 30 && std::abs(f1) > 1e-10 && f1 != f0; ++i) {
        const double r2 = std::clamp(r1 - f1 * (r1 - r0) / (f1 - f0), 0.5 * r0, 1.5 * r1);
        r0 = r1;
        f0 = f1;
        r1 = r2;
        f1 = probability_inside_circle(r1, big, small) - kTargetProbability;
    }
    return r1;
}

}  // namespace

ErrorFigures error_figures(const Eigen::Matrix3d& cov_enu_m2) {
    const Eigen::Matrix2d horizontal = cov_enu_m2.topLeftCorner<2, 2>();
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(horizontal);
    const Eigen::Vector2d axis_var = eig.eigenvalues().cwiseMax(0.0);
    ErrorFigures f{};
    f.epx_m = kZ95TwoSided * std::sqrt(std::max(0.0, cov_enu_m2(0, 0)));
    f.epy_m = kZ95TwoSided * std::sqrt(std::max(0.0, cov_enu_m2(1, 1)));
    f.epv_m = kZ95TwoSided * std::sqrt(std::max(0.0, cov_enu_m2(2, 2)));
    f.eph_m = horizontal_radius_95(std::sqrt(axis_var(0)), std::sqrt(axis_var(1)));
    return f;
}

double horizontal_sigma_m(const Eigen::Matrix3d& cov_enu_m2) {
    return std::sqrt(std::max(cov_enu_m2(0, 0) + cov_enu_m2(1, 1), 0.0));
}

}  // namespace seampos::engine
