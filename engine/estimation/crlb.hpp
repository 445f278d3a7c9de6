// Cramér-Rao lower bounds on position error for the geometries seampos ranges
// in (docs/eval.md). Pure functions: anchors, the true position and the noise
// model in; the bound on any unbiased estimator's covariance out. For Gaussian
// range noise the Fisher information is HᵀWH (H: unit line-of-sight Jacobian,
// W = diag(1/σᵢ²)), so the bound is (HᵀWH)⁻¹ (thesis §2.1.3, App A.3).
#pragma once

#include <Eigen/Core>
#include <limits>
#include <optional>
#include <vector>

namespace seampos::engine::crlb {

inline constexpr double kUnbounded = std::numeric_limits<double>::infinity();

// The bound over every unknown: position (dims columns), then a clock-bias
// column when the model has one. A singular information matrix (collinear
// anchors seen along their line, fewer anchors than unknowns) is reported as
// unbounded: bounded = false, cov empty and the RMSE figures +infinity, never NaN.
struct PositionBound {
    bool bounded = false;
    int dims = 2;
    Eigen::MatrixXd cov;                  // m² (and m·m, m² for the bias in range units)
    double rmse_m = kUnbounded;           // sqrt(trace of the position block)
    double horizontal_rmse_m = kUnbounded;  // sqrt(cov_ee + cov_nn)
    double bias_sigma_m = kUnbounded;     // sqrt(cov_bb) when there is a bias column
};

// Bound from a Jacobian (rows: measurements; first `dims` columns position) and
// each measurement's 1σ (metres). A σ ≤ 0 or non-finite row carries no information.
PositionBound bound_from_jacobian(const Eigen::MatrixXd& h, const std::vector<double>& sigma_m,
                                  int dims);

// Two-way / synchronised TOA ranges rᵢ = ‖x − aᵢ‖ + nᵢ. dims = 2 uses east/north
// only (the thesis's 2D positioning); dims = 3 all three axes.
PositionBound toa_bound(const std::vector<Eigen::Vector3d>& anchors_m,
                        const Eigen::Vector3d& position_m, const std::vector<double>& sigma_m,
                        int dims = 2);

// Pseudoranges ρᵢ = ‖x − aᵢ‖ + b + nᵢ with an unknown common clock bias b (in
// metres): GNSS, an AP's TOA against its unsynchronised clock (thesis eq 4.2),
// or locating an AP from reference positions (the AP is then `position_m`).
PositionBound pseudorange_bound(const std::vector<Eigen::Vector3d>& anchors_m,
                                const Eigen::Vector3d& position_m,
                                const std::vector<double>& sigma_m, int dims = 3);

// TOA ranges whose rows marked `common` share one clock error c ~ N(0, common_sigma_m²)
// (APs all set to one reference clock, the thesis's Net-time): the error is a bias
// column on those rows with that prior. common_sigma_m → 0 is toa_bound; → ∞ is an
// unknown bias on those rows.
PositionBound common_error_bound(const std::vector<Eigen::Vector3d>& anchors_m,
                                 const Eigen::Vector3d& position_m, const std::vector<double>& sigma_m,
                                 const std::vector<bool>& common, double common_sigma_m, int dims = 2);

// A satellite direction: azimuth clockwise from true north, elevation above the horizon.
struct AzEl {
    double azimuth_deg = 0.0;
    double elevation_deg = 0.0;
};

// Unit vector from the receiver to the satellite in ENU.
Eigen::Vector3d line_of_sight_enu(const AzEl& sat);

// Dilution of precision of a sky: H rows [−losᵀ, 1], DOPs from the diagonal of (HᵀH)⁻¹.
struct Dop {
    bool bounded = false;  // false: fewer than 4 usable satellites or a degenerate sky
    double hdop = kUnbounded;
    double vdop = kUnbounded;
    double pdop = kUnbounded;
    double tdop = kUnbounded;
    double gdop = kUnbounded;
};
Dop dop(const std::vector<AzEl>& sky);

// A finite value, or empty for an unbounded one (JSON null).
inline std::optional<double> finite(double v) {
    if (v == kUnbounded || v != v) return std::nullopt;
    return v;
}

}  // namespace seampos::engine::crlb
