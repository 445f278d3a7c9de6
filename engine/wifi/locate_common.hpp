// engine/locate_common: pieces the AP locators share (engine/waploc for beacon
// pseudoranges, engine/ftm_locator for FTM ranges): the line-of-sight unit
// vector, the Cholesky factor of a reference fix's covariance, the robust losses
// of their IRLS solves, the references' main line
// (a straight walk leaves the AP's side of it open) and HDOP-driven reference
// replacement (thesis §4.4.2). Pure.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <vector>

namespace seampos::engine {

// χ² with 2 degrees of freedom at 99 %: a horizontal position outside this
// Mahalanobis distance² of another is a different answer, not the same one.
inline constexpr double kChi2TwoDof99 = 9.21;

enum class RobustLoss : std::uint8_t { None, Huber, Cauchy };

// Tuning of the robust losses, in σ of the normalised residual.
struct RobustTuning {
    double huber_k = 1.345;   // 95 % efficiency under Gaussian noise
    double cauchy_c = 2.3849; // 95 % efficiency under Gaussian noise

    bool operator==(const RobustTuning&) const = default;
};

// Unit vector from the AP to the receiver (∂‖rx − ap‖/∂ap = −los); zero when
// they coincide, so Jacobians stay finite.
Eigen::Vector3d unit_from(const Eigen::Vector3d& ap, const Eigen::Vector3d& rx);

// L with L·Lᵀ = cov (a reference fix's covariance, e = L·z for correlated fix
// errors); the square root of the diagonal when cov is not positive definite.
Eigen::Matrix3d covariance_chol(const Eigen::Matrix3d& cov);

// IRLS weight ψ(u)/u and loss ρ(u) of a normalised residual u = r/σ.
double robust_weight(RobustLoss loss, double u, const RobustTuning& t);
double robust_rho(RobustLoss loss, double u, const RobustTuning& t);

// The horizontal positions' centroid, main direction (unit) and RMS spread
// across that direction.
struct ReferenceLine {
    Eigen::Vector2d centre = Eigen::Vector2d::Zero();
    Eigen::Vector2d dir = Eigen::Vector2d::UnitX();
    double cross_spread_m = 0.0;
};
ReferenceLine reference_line(const std::vector<Eigen::Vector3d>& positions_m);

// Dynamic replacement: the index whose swap for `candidate` gives the lowest
// HDOP seen from `ap` (without a solution yet: from the positions' centroid),
// only when that is lower than the current HDOP.
std::optional<std::size_t> hdop_replacement(std::vector<Eigen::Vector3d> positions_m,
                                            const Eigen::Vector3d& candidate_m,
                                            const std::optional<Eigen::Vector3d>& ap_m);

}  // namespace seampos::engine
