// Shared by the waploc consistency tests: the thesis's single-phone walk and
// the NEES of a 2D AP solution.
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <cmath>

#include "engine/waploc.hpp"

namespace seampos::test {

// 1 m/s round the 80 m square that the APs stand in (table4-1-single-gnss's walk).
inline Eigen::Vector3d on_square(double t_s) {
    const double s = std::fmod(t_s, 320.0);
    const int side = static_cast<int>(s / 80.0);
    const double f = s - side * 80.0;
    const Eigen::Vector3d corners[4] = {{-40, -40, 1.5}, {40, -40, 1.5}, {40, 40, 1.5}, {-40, 40, 1.5}};
    return corners[side] + (corners[(side + 1) % 4] - corners[side]) * (f / 80.0);
}

// Normalised estimation error squared of the horizontal position (2 dof).
inline double nees_2d(const engine::ApSolution& s, const Eigen::Vector3d& truth) {
    const Eigen::Vector2d e = (s.ap_enu_m - truth).head<2>();
    return e.dot(s.cov_enu_m2.topLeftCorner<2, 2>().ldlt().solve(e));
}

}  // namespace seampos::test
