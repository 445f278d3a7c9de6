// Shared by the waploc consistency tests: the thesis's single-phone walk and
// the NEES of a 2D AP solution.
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <string>

#include "engine/wifi/waploc.hpp"

namespace seampos::test {

// 1 m/s round the 80 m square that the APs stand in (table4-1-single-gnss's walk).
inline Eigen::Vector3d on_square(double t_s) {
    const double s = std::fmod(t_s, 320.0);
    const int side = static_cast<int>(s / 80.0);
    const double f = s - side * 80.0;
    const Eigen::Vector3d corners[4] = {{-40, -40, 1.5}, {40, -40, 1.5}, {40, 40, 1.5}, {-40, 40, 1.5}};
    return corners[side] + (corners[(side + 1) % 4] - corners[side]) * (f / 80.0);
}

// One beacon's pseudorange observation at a fix: sent at t_tx_ap_ns (AP clock, ns),
// received at t_rx_utc_ns, the fix reported at rx_reported_m with a fix_sigma_m
// horizontal-and-vertical 1σ, its epoch epoch_utc_ns.
inline engine::ApObservation beacon_observation(const std::string& device, std::int64_t t_tx_ap_ns,
                                                std::int64_t t_rx_utc_ns, double sigma_t_ns,
                                                const Eigen::Vector3d& rx_reported_m, double fix_sigma_m,
                                                std::int64_t epoch_utc_ns) {
    engine::ApObservation o;
    o.device = device;
    o.t_tx_ap = hal::ap_tsf_from_ns(t_tx_ap_ns);
    o.t_rx_utc = hal::utc_from_ns(t_rx_utc_ns);
    o.t_rx_sigma_ns = sigma_t_ns;
    o.tx_sigma_ns = 0.0;
    o.rx_enu_m = rx_reported_m;
    o.rx_cov_enu_m2 = Eigen::Matrix3d::Identity() * fix_sigma_m * fix_sigma_m;
    o.reference_utc = hal::utc_from_ns(epoch_utc_ns);
    return o;
}

// Normalised estimation error squared of the horizontal position (2 dof).
inline double nees_2d(const engine::ApSolution& s, const Eigen::Vector3d& truth) {
    const Eigen::Vector2d e = (s.ap_enu_m - truth).head<2>();
    return e.dot(s.cov_enu_m2.topLeftCorner<2, 2>().ldlt().solve(e));
}

}  // namespace seampos::test
