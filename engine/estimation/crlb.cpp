#include "engine/estimation/crlb.hpp"

#include <Eigen/Eigenvalues>
#include <cmath>
#include <numbers>

namespace seampos::engine::crlb {

namespace {

// An information matrix whose smallest eigenvalue is below this share of its
// largest is treated as singular: its inverse would be numerical noise (a
// condition number of 1e10 means a bound 1e5 times the noise at the least).
constexpr double kRelativeEigenFloor = 1e-10;

bool usable_sigma(double s) { return std::isfinite(s) && s > 0.0; }

// Rows of unit vectors from each anchor towards the position (the gradient of
// ‖x − a‖ with respect to x), over the first `dims` axes.
Eigen::MatrixXd range_jacobian(const std::vector<Eigen::Vector3d>& anchors_m,
                               const Eigen::Vector3d& position_m, int dims, bool bias_column) {
    const auto rows = static_cast<Eigen::Index>(anchors_m.size());
    Eigen::MatrixXd h = Eigen::MatrixXd::Zero(rows, dims + (bias_column ? 1 : 0));
    for (Eigen::Index i = 0; i < rows; ++i) {
        const Eigen::Vector3d d = position_m - anchors_m[static_cast<std::size_t>(i)];
        const Eigen::VectorXd d_used = d.head(dims);
        const double norm = d_used.norm();
        // An anchor exactly at the position has no defined direction: no information.
        if (norm > 0.0) h.row(i).head(dims) = (d_used / norm).transpose();
        if (bias_column) h(i, dims) = 1.0;
    }
    return h;
}

}  // namespace

PositionBound bound_from_jacobian(const Eigen::MatrixXd& h, const std::vector<double>& sigma_m,
                                  int dims) {
    PositionBound out;
    out.dims = dims;
    const Eigen::Index n = h.cols();
    Eigen::MatrixXd info = Eigen::MatrixXd::Zero(n, n);
    for (Eigen::Index i = 0; i < h.rows(); ++i) {
        const auto k = static_cast<std::size_t>(i);
        if (k >= sigma_m.size() || !usable_sigma(sigma_m[k])) continue;
        info += h.row(i).transpose() * h.row(i) / (sigma_m[k] * sigma_m[k]);
    }
    if (n == 0 || h.rows() < n) return out;
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(info);
    const double max_ev = eig.eigenvalues().maxCoeff();
    if (!(max_ev > 0.0) || eig.eigenvalues().minCoeff() <= kRelativeEigenFloor * max_ev) return out;

    out.bounded = true;
    out.cov = eig.eigenvectors() * eig.eigenvalues().cwiseInverse().asDiagonal() *
              eig.eigenvectors().transpose();
    out.rmse_m = std::sqrt(out.cov.topLeftCorner(dims, dims).trace());
    out.horizontal_rmse_m = std::sqrt(out.cov(0, 0) + (dims > 1 ? out.cov(1, 1) : 0.0));
    if (n > dims) out.bias_sigma_m = std::sqrt(out.cov(dims, dims));
    return out;
}

PositionBound toa_bound(const std::vector<Eigen::Vector3d>& anchors_m,
                        const Eigen::Vector3d& position_m, const std::vector<double>& sigma_m,
                        int dims) {
    return bound_from_jacobian(range_jacobian(anchors_m, position_m, dims, false), sigma_m, dims);
}

PositionBound pseudorange_bound(const std::vector<Eigen::Vector3d>& anchors_m,
                                const Eigen::Vector3d& position_m,
                                const std::vector<double>& sigma_m, int dims) {
    return bound_from_jacobian(range_jacobian(anchors_m, position_m, dims, true), sigma_m, dims);
}

PositionBound common_error_bound(const std::vector<Eigen::Vector3d>& anchors_m,
                                 const Eigen::Vector3d& position_m, const std::vector<double>& sigma_m,
                                 const std::vector<bool>& common, double common_sigma_m, int dims) {
    if (!(common_sigma_m > 0.0)) return toa_bound(anchors_m, position_m, sigma_m, dims);
    const Eigen::MatrixXd ranges = range_jacobian(anchors_m, position_m, dims, true);
    Eigen::MatrixXd h = Eigen::MatrixXd::Zero(ranges.rows() + 1, ranges.cols());
    h.topRows(ranges.rows()) = ranges;
    for (Eigen::Index i = 0; i < ranges.rows(); ++i) {
        const auto k = static_cast<std::size_t>(i);
        if (k >= common.size() || !common[k]) h(i, dims) = 0.0;
    }
    // The prior on the shared error is one more measurement of it.
    h(ranges.rows(), dims) = 1.0;
    std::vector<double> sigma(sigma_m);
    sigma.resize(anchors_m.size(), 0.0);
    sigma.push_back(common_sigma_m);
    return bound_from_jacobian(h, sigma, dims);
}

Eigen::Vector3d line_of_sight_enu(const AzEl& sat) {
    const double az = sat.azimuth_deg * std::numbers::pi / 180.0;
    const double el = sat.elevation_deg * std::numbers::pi / 180.0;
    return {std::sin(az) * std::cos(el), std::cos(az) * std::cos(el), std::sin(el)};
}

Dop dop(const std::vector<AzEl>& sky) {
    Dop out;
    const auto rows = static_cast<Eigen::Index>(sky.size());
    Eigen::MatrixXd h(rows, 4);
    for (Eigen::Index i = 0; i < rows; ++i) {
        // ∂ρ/∂x = −los (moving towards the satellite shortens the range); bias column 1.
        h.row(i).head(3) = -line_of_sight_enu(sky[static_cast<std::size_t>(i)]).transpose();
        h(i, 3) = 1.0;
    }
    // Unit σ: the bound's diagonal is then the DOP², by definition.
    const PositionBound b = bound_from_jacobian(h, std::vector<double>(sky.size(), 1.0), 3);
    if (!b.bounded) return out;
    out.bounded = true;
    out.hdop = std::sqrt(b.cov(0, 0) + b.cov(1, 1));
    out.vdop = std::sqrt(b.cov(2, 2));
    out.pdop = std::sqrt(b.cov(0, 0) + b.cov(1, 1) + b.cov(2, 2));
    out.tdop = std::sqrt(b.cov(3, 3));
    out.gdop = std::sqrt(b.cov.trace());
    return out;
}

}  // namespace seampos::engine::crlb
