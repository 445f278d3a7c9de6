// engine/wifi_position: a device's position from located, clock-synced APs
// (thesis §3.5.2): Gauss-Newton with Levenberg-Marquardt damping on the
// synced pseudoranges r_i = c·(T_rx − t_tx − offset_i(T_rx)) = ‖x − a_i‖ (+ b),
// unknowns east, north (+ the device clock bias b in metres when the device
// time is not GNSS-disciplined). Pure and deterministic; docs/waploc.md.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <vector>

#include "engine/core/fix.hpp"
#include "engine/core/frame.hpp"
#include "engine/wifi/sync.hpp"
#include "engine/wifi/waploc.hpp"

namespace seampos::engine {

struct ApRangeInput {
    Eigen::Vector3d ap_enu_m = Eigen::Vector3d::Zero();
    Eigen::Matrix3d ap_cov_enu_m2 = Eigen::Matrix3d::Zero();
    double range_m = 0.0;        // synced pseudorange
    double range_sigma_m = 0.0;  // timing part: c·√(σ_rx² + σ_tx² + σ_offset²)
    // The part of range_sigma_m shared with this AP's other ranges: its clock
    // offset's error (c·σ_offset), correlated between two ranges Δt apart by
    // exp(−Δt / common_correlation_s) (a servo-held clock), or fully (0: an
    // estimate's error, constant over a position window).
    double common_sigma_m = 0.0;
    double common_correlation_s = 0.0;
};

// One range per AP from its ranges in a position window (non-empty, one AP,
// received at t_utc, the newest last): the best linear unbiased mean under
// their own variances and the correlated common part, with its variance. The
// newest range's AP position. The device's motion within the window is not
// modelled: at walking speed over 0.5 s it moves the mean range by a quarter
// metre at most. At most kMaxWindowRanges, the newest.
inline constexpr std::size_t kMaxWindowRanges = 64;
ApRangeInput combine_window_ranges(const std::vector<ApRangeInput>& ranges, const std::vector<hal::UtcTime>& t_utc);

// A synced range from a beacon and its AP's clock state (engine/sync, with the
// AP's range known so the offset excludes propagation). Empty otherwise.
std::optional<ApRangeInput> synced_range(const BeaconTiming& beacon, const ApClockState& clock,
                                         const ClockNoise& noise, const Eigen::Vector3d& ap_enu_m,
                                         const Eigen::Matrix3d& ap_cov_enu_m2);
// The same from waploc's fitted clock (b0 + b1·(t − t0)); σ from its covariance.
std::optional<ApRangeInput> synced_range(const BeaconTiming& beacon, const ApSolution& ap);
// The same from an AP whose clock a servo holds on UTC to offset_sigma_ns
// (PTP or its own GNSS): its transmit time is UTC, so nothing is estimated.
ApRangeInput utc_clock_range(const BeaconTiming& beacon, double offset_sigma_ns, const Eigen::Vector3d& ap_enu_m,
                             const Eigen::Matrix3d& ap_cov_enu_m2);

struct WifiPositionConfig {
    bool estimate_device_bias = false;  // true when the device time is not GNSS-disciplined
    double device_up_m = 0.0;           // the device's assumed height (ENU up)
    double assumed_up_sigma_m = 3.0;    // reported as the up variance
    int max_iterations = 30;
    double tolerance_m = 1e-4;

    bool operator==(const WifiPositionConfig&) const = default;
};

struct WifiPositionSolution {
    bool valid = false;
    Eigen::Vector3d enu_m = Eigen::Vector3d::Zero();
    Eigen::Matrix3d cov_enu_m2 = Eigen::Matrix3d::Zero();  // up: assumed
    std::optional<double> bias_m;         // when estimated
    std::optional<double> bias_sigma_m;
    double hdop = 0.0;
    double residual_rms_m = 0.0;
    std::size_t used = 0;
    int iterations = 0;
    bool converged = false;
};

namespace wifi_position_model {
// x = [east, north, bias_m]; bias ignored (and its Jacobian column zero) when !with_bias.
double range(const Eigen::Vector3d& x, double up_m, const Eigen::Vector3d& ap_m, bool with_bias);
Eigen::RowVector3d jacobian(const Eigen::Vector3d& x, double up_m, const Eigen::Vector3d& ap_m,
                            bool with_bias);
}  // namespace wifi_position_model

// Needs 3 APs (4 with the bias). initial: a start (e.g. the last fix), else the APs' centroid.
WifiPositionSolution locate_device(const std::vector<ApRangeInput>& ranges,
                                   const WifiPositionConfig& config,
                                   const std::optional<Eigen::Vector2d>& initial_en_m = std::nullopt);

// The WiFi fix a valid solution makes (source wifi, 2D, WGS84 through `frame`).
Fix wifi_fix_of(const WifiPositionSolution& solution, const std::string& device, hal::MonoTime t_mono,
                hal::UtcTime t_utc, const LocalFrame& frame);

}  // namespace seampos::engine
