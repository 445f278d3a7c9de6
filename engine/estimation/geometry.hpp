// Line-of-sight geometry every ranging solve shares: the unit vector whose
// components are a range's partial derivatives.
#pragma once

#include <Eigen/Core>

namespace seampos::engine {

// Unit vector from `from` towards `to` (∂‖to − from‖/∂from = −unit_from(from, to));
// zero when they coincide (within 1 nm), so Jacobians stay finite.
Eigen::Vector3d unit_from(const Eigen::Vector3d& from, const Eigen::Vector3d& to);

}  // namespace seampos::engine
