// engine/ap_tracker: continual refinement of one located AP (thesis §4.4
// "estimates are refined as fixes arrive", done as a filter). After waploc's
// batch solve has locked on, an extended Kalman filter carries the AP's
// position and its clock [east, north, bias, drift] and takes every further
// pseudorange in time order. The clock gets the AP oscillator's process noise,
// so its wander over minutes (which a straight line b0 + b1·t cannot follow)
// is tracked instead of being fitted into the position. Pure; docs/wifi-chain.md.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <map>
#include <optional>
#include <string>

#include "engine/wifi/sync.hpp"
#include "engine/core/clock_mapping.hpp"
#include "engine/wifi/waploc.hpp"
#include "hal/time.hpp"

namespace seampos::engine {

struct ApTrackerConfig {
    ClockNoise clock = kApClockNoise;  // the AP oscillator (engine/wifi/sync.hpp)
    double gate_chi2 = 16.0;          // 1-dof innovation gate (4σ)
    int relock_after_gated = 10;      // this many consecutive gated pseudoranges: lost
    double max_step_back_s = 2.0;     // older pseudoranges than this behind the filter: dropped
    // GNSS position errors stay correlated for tens of seconds (multipath,
    // atmosphere; the simulator's Gauss-Markov 20 s). A device's fix error then
    // counts once per this long, not once per beacon: each pseudorange's fix
    // variance is scaled by correlation / (time since that device's previous one).
    double fix_error_correlation_s = 0.0;
    // The batch solution's covariance ignores the clock's wander over its span,
    // so the filter starts no surer than this about the position (and the bias,
    // which moves with it); the filter then re-learns them with the wander modelled.
    double start_position_sigma_m = 5.0;

    bool operator==(const ApTrackerConfig&) const = default;
};

struct ApTrackerCounters {
    std::uint64_t updates = 0;
    std::uint64_t gated = 0;
    std::uint64_t out_of_order = 0;
    std::uint64_t lost = 0;
};

// The model, exposed for the Jacobian test. x = [e, n, b_m, b1_mps].
namespace ap_tracker_model {
double pseudorange(const Eigen::Vector4d& x, double ap_up_m, const Eigen::Vector3d& rx_m);
Eigen::RowVector4d jacobian(const Eigen::Vector4d& x, double ap_up_m, const Eigen::Vector3d& rx_m);
Eigen::Matrix4d transition(double dt_s);
Eigen::Matrix4d process_noise(double dt_s, const ClockNoise& noise);  // m², m²/s², ...
}  // namespace ap_tracker_model

enum class TrackOutcome : std::uint8_t { Updated, Gated, OutOfOrder, Lost };

class ApTracker {
public:
    // Starts from a batch solution (its state at its last pseudorange time).
    ApTracker(const ApSolution& lock, hal::UtcTime t_lock_utc, ApTrackerConfig config = {});

    // One pseudorange (the same observation the locator takes).
    TrackOutcome update(const ApObservation& obs);
    // The current estimate in waploc's terms (b0 at t0 = the filter time).
    ApSolution solution() const;
    bool lost() const { return lost_; }
    const ApTrackerCounters& counters() const { return counters_; }

private:
    void predict_to(hal::UtcTime t);

    ApTrackerConfig config_;
    ApTrackerCounters counters_;
    ApSolution base_;                 // the lock's bookkeeping (anchor, counts, hdop)
    hal::UtcTime t_;
    double ap_up_m_ = 0.0;
    Eigen::Vector4d x_ = Eigen::Vector4d::Zero();
    Eigen::Matrix4d p_ = Eigen::Matrix4d::Zero();
    int consecutive_gated_ = 0;
    bool lost_ = false;
    std::uint64_t used_ = 0;
    std::map<std::string, hal::UtcTime> last_by_device_;  // for the fix-error correlation
};

}  // namespace seampos::engine
