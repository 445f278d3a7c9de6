#include "engine/estimation/geometry.hpp"

namespace seampos::engine {

Eigen::Vector3d unit_from(const Eigen::Vector3d& from, const Eigen::Vector3d& to) {
    const Eigen::Vector3d d = to - from;
    const double n = d.norm();
    return n > 1e-9 ? Eigen::Vector3d(d / n) : Eigen::Vector3d::Zero();
}

}  // namespace seampos::engine
