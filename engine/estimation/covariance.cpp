#include "engine/estimation/covariance.hpp"

namespace seampos::engine {

Eigen::Matrix3d covariance_chol(const Eigen::Matrix3d& cov) {
    const Eigen::LLT<Eigen::Matrix3d> llt(cov);
    if (llt.info() == Eigen::Success) return llt.matrixL();
    return cov.diagonal().cwiseMax(0.0).cwiseSqrt().asDiagonal();
}

}  // namespace seampos::engine
