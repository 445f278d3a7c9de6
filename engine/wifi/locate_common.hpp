// engine/locate_common: pieces the AP locators share (engine/waploc for beacon
// pseudoranges, engine/ftm_locator for FTM ranges): the references' main line
// (a straight walk leaves the AP's side of it open) and HDOP-driven reference
// replacement (thesis §4.4.2). Pure. Their solver, robust losses, unit vectors
// and covariances are engine/estimation's.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <vector>

#include "engine/estimation/covariance.hpp"
#include "engine/estimation/geometry.hpp"
#include "engine/estimation/robust.hpp"

namespace seampos::engine {

// χ² with 2 degrees of freedom at 99 %: a horizontal position outside this
// Mahalanobis distance² of another is a different answer, not the same one.
inline constexpr double kChi2TwoDof99 = 9.21;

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

// HDOP of reference positions seen from an AP at ap_m (2D position + bias,
// unit σ; App A.3). +infinity when singular (fewer than 3 or collinear along the view).
double waploc_hdop(const std::vector<Eigen::Vector3d>& references_m, const Eigen::Vector3d& ap_m);

}  // namespace seampos::engine
