// engine/ftm_locator: locating one access point from 802.11mc FTM ranges
// taken where a device had a GNSS fix, jointly with one constant range bias
// per device (a chipset / AP-pair calibration offset):
//     r_i = ‖x_rx,i − x_ap‖ + β_d(i) + n_i
// State [east, north, β_1 … β_D] (D devices that ranged this AP; the AP height
// is assumed as waploc assumes it). Weighted robust (Huber, then Cauchy) IRLS
// Levenberg-Marquardt, weak Gaussian prior on every β; references selected and
// replaced by HDOP (bounded memory); mirror-ambiguity test. Pure and
// deterministic. docs/wifi-ftm-engine.md.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "engine/wifi/locate_common.hpp"
#include "hal/time.hpp"

namespace seampos::engine {

// One FTM range paired with the device's GNSS position.
struct FtmObservation {
    std::string device;
    hal::UtcTime t_utc;                  // the range's time
    double range_m = 0.0;                // as reported (bias included)
    double range_var_m2 = 0.0;           // the reported spread
    Eigen::Vector3d rx_enu_m = Eigen::Vector3d::Zero();           // the reference fix
    Eigen::Matrix3d rx_cov_enu_m2 = Eigen::Matrix3d::Identity();  // its covariance
    hal::UtcTime reference_utc;          // the fix epoch: one reference per (device, epoch)
    Eigen::Vector3d rx_offset_m = Eigen::Vector3d::Zero();  // receiver − fix (interpolated motion)
};

struct FtmRangeSample {
    hal::UtcTime t_utc;
    double range_m = 0.0;
    double range_var_m2 = 0.0;
    Eigen::Vector3d rx_offset_m = Eigen::Vector3d::Zero();
};

// One fix epoch of one device and the ranges to this AP taken in its interval.
struct FtmReference {
    std::string device;
    hal::UtcTime epoch_utc;
    Eigen::Vector3d rx_enu_m = Eigen::Vector3d::Zero();
    Eigen::Matrix3d rx_cov_enu_m2 = Eigen::Matrix3d::Identity();
    std::vector<FtmRangeSample> ranges;
};

struct FtmLocatorConfig {
    std::size_t max_references = 24;           // bounded memory: HDOP replacement beyond this
    std::size_t max_ranges_per_reference = 4;  // the latest ones are kept
    double min_reference_spacing_m = 0.5;      // a new epoch this close to a reference is dropped
    double bias_prior_m = 0.0;                 // weak prior on every device's β ...
    double bias_prior_sigma_m = 3.0;           // ... N(0, 3²): never the simulator's value
    double assumed_up_m = 0.0;                 // AP height relative to the references' mean
    double assumed_up_sigma_m = 3.0;           // reported as the up variance
    RobustTuning robust;                       // Huber k, Cauchy c (in σ)
    double outlier_sigma = 3.0;                // |residual| above this many σ: an outlier
    double mirror_min_cost_gap = 4.5;          // robust cost gap (≈ Δχ²/2) to the mirror image
    double mirror_min_separation_m = 2.0;      // mirror images closer than this are one answer
    std::size_t min_references = 3;            // to solve at all
    std::size_t min_located_references = 10;   // to count as located: a few fixes' errors averaged
    int max_iterations = 50;
    double tolerance_m = 1e-4;
    // One device's fix errors are correlated over this (GNSS multipath and
    // atmosphere; waploc's key of the same name): a reference's fix
    // covariance is scaled by Σ_j exp(−|t_i − t_j|/τ) over the device's
    // references, so correlated fixes count about once per τ. 0: independent.
    double fix_error_correlation_s = 20.0;

    bool operator==(const FtmLocatorConfig&) const = default;
};

struct FtmApSolution {
    bool valid = false;                  // a finite, non-singular solution exists
    bool ambiguous = true;               // its mirror across the references' line fits as well
    bool located = false;                // valid, unambiguous, finite HDOP
    Eigen::Vector3d ap_enu_m = Eigen::Vector3d::Zero();
    Eigen::Matrix3d cov_enu_m2 = Eigen::Matrix3d::Zero();  // up: assumed_up_sigma_m²
    Eigen::MatrixXd cov_state;           // [east, north, β_devices…] (m²)
    std::vector<std::string> devices;    // β order (sorted)
    Eigen::VectorXd bias_m;
    Eigen::VectorXd bias_sigma_m;
    double hdop = 0.0;                   // waploc_hdop of the references (position + one bias)
    double residual_rms_m = 0.0;
    double cost = 0.0;                   // robust cost at the solution (incl. prior)
    double mirror_cost = 0.0;            // the same at the best mirror-side solution (+inf: none)
    double cross_spread_m = 0.0;         // RMS spread of the references across their main line
    std::size_t reference_count = 0;
    std::size_t range_count = 0;
    std::size_t outlier_count = 0;
    int iterations = 0;
    bool converged = false;

    // This device's β and its 1σ, when the solution has it.
    std::optional<std::pair<double, double>> bias_of(const std::string& device) const;
};

// The model and its Jacobian (for the tests): x = [e, n, β_0 …], the range's
// device is bias index k.
namespace ftm_model {
double range(const Eigen::VectorXd& x, double ap_up_m, const Eigen::Vector3d& rx_m, int k);
Eigen::RowVectorXd jacobian(const Eigen::VectorXd& x, double ap_up_m, const Eigen::Vector3d& rx_m, int k);
}  // namespace ftm_model

// One robust LM solve over references (what FtmLocator runs); initial: a warm start.
FtmApSolution solve_ftm_ap(const std::vector<FtmReference>& refs, const FtmLocatorConfig& config,
                           const std::optional<Eigen::Vector2d>& initial_en_m = std::nullopt);

struct FtmLocatorCounters {
    std::uint64_t observations = 0;
    std::uint64_t references_added = 0;
    std::uint64_t references_replaced = 0;
    std::uint64_t references_declined = 0;   // the set is full and no swap improves HDOP
    std::uint64_t too_close = 0;
    std::uint64_t solves = 0;
    std::uint64_t failed_solves = 0;
};

class FtmLocator {
public:
    explicit FtmLocator(FtmLocatorConfig config = {});
    // Adds without solving; true when the references changed.
    bool add(const FtmObservation& obs);
    // Solves when something was added since the last solve.
    const FtmApSolution& solve_pending();
    // Cramér-Rao bound on the horizontal AP position for the current references
    // (Gaussian model, the solver's weights and β prior) at the true position.
    std::optional<double> position_bound_m(const Eigen::Vector3d& ap_true_enu_m) const;

    const FtmApSolution& solution() const { return solution_; }
    const std::vector<FtmReference>& references() const { return refs_; }
    const FtmLocatorCounters& counters() const { return counters_; }
    const FtmLocatorConfig& config() const { return config_; }

private:
    bool offer(FtmReference ref);
    bool replace_by_hdop(FtmReference ref);

    FtmLocatorConfig config_;
    FtmLocatorCounters counters_;
    FtmApSolution solution_;
    std::vector<FtmReference> refs_;
    bool dirty_ = false;
};

}  // namespace seampos::engine
