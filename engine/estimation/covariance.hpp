// Covariances from information matrices and back, and their Cholesky factors.
// One place decides when an information matrix is too ill-conditioned to
// invert, so every solver reports "not determined" the same way.
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <algorithm>
#include <optional>

namespace seampos::engine {

// An LDLT pivot below this fraction of the largest is a direction the data do
// not determine: its variance would be rounding noise, not information.
inline constexpr double kMinPivotRatio = 1e-12;

// The covariance of an estimate from its information matrix (the normal
// matrix JᵀWJ plus any prior, at the solution); none when LDLT fails or a
// pivot is below kMinPivotRatio of the largest (the floor keeps an all-zero
// matrix rejected rather than compared with 0).
template <typename Mat>
std::optional<Mat> covariance_from_information(const Mat& info) {
    const auto ldlt = info.ldlt();
    const auto d = ldlt.vectorD();
    if (ldlt.info() != Eigen::Success || d.minCoeff() <= kMinPivotRatio * std::max(d.maxCoeff(), 1e-300)) {
        return std::nullopt;
    }
    return Mat(ldlt.solve(Mat::Identity(info.rows(), info.cols())));
}

// The information matrix of a covariance known to be positive definite (a
// prior built from variances and correlations): LDLT, no conditioning check.
template <typename Mat>
Mat information_from_covariance(const Mat& cov) {
    return cov.ldlt().solve(Mat::Identity(cov.rows(), cov.cols()));
}

// L with L·Lᵀ = cov (e = L·z draws or correlates errors of covariance cov);
// the square root of the diagonal when cov is not positive definite.
Eigen::Matrix3d covariance_chol(const Eigen::Matrix3d& cov);

}  // namespace seampos::engine
