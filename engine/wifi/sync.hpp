// engine/sync: one access point's clock against GNSS time (thesis §3.3-3.4,
// "direct synchronisation" of §3.4.2), from the beacons a device hears while
// its own clock is GNSS-disciplined (engine/time's ClockMapper).
//
// State x = [offset_ns, rate_ppb]: offset = UTC − AP clock at the filter's
// time, rate = d(offset)/dt (1 ppb × 1 s = 1 ns). A beacon sent at AP time
// t_tx and received at UTC T_rx, at propagation distance d, observes
//     y = T_rx − t_tx − d/c = offset(T_rx) + noise.
// When d is unknown (the AP not yet located) the filter tracks offset + d/c and
// says so (includes_propagation). The pseudorange bias of waploc is
// b = c·offset. Pure and deterministic; see docs/sync.md.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <deque>
#include <optional>
#include <vector>

#include "engine/estimation/allan.hpp"
#include "engine/estimation/constants.hpp"
#include "engine/core/clock_mapping.hpp"
#include "hal/time.hpp"
#include "hal/wifi.hpp"

namespace seampos::engine {

// An AP oscillator as the thesis measured one (Fig 3-16: 2.3 ns at 1 s, 6.1 ns
// at 10 s, white FM from 1 s to 10 s): h0 = 2·(2.3e-9)²·1 s; random-walk FM far
// below it. The simulator's Table 4-1 / §3.5.2 scenarios use the same clock.
inline constexpr ClockNoise kApClockNoise{1.06e-17, 7e-24};

struct ApClockSyncConfig {
    // The AP oscillator's power-law noise (white FM h0, random-walk FM h_-2):
    // kApClockNoise by default; the other three types are not in the two-state
    // model (docs/sync.md says how to fold them in).
    ClockNoise noise = kApClockNoise;
    double tx_sigma_ns = 1.0;                // AP transmit timestamp jitter (ns vendor IE)
    double unknown_range_sigma_m = 30.0;     // spread of d/c folded in when d is unknown
    double initial_rate_sigma_ppb = 100e3;   // 100 ppm: any crystal is inside this
    double gate_chi2 = 16.0;                 // 1-dof innovation gate (4σ)
    int restart_after_gated = 5;             // consecutive gated beacons → restart
    double max_gap_s = 5.0;                  // longer without a beacon → restart the offset
    double resync_interval_s = 0.0;          // > 0: restart every this many s (thesis Tests 3-4: 10)
    std::size_t allan_samples = 4096;        // phase samples kept for the Allan report

    bool operator==(const ApClockSyncConfig&) const = default;
};

// One beacon's timing, already in the right clock domains.
struct BeaconTiming {
    hal::UtcTime t_rx_utc;               // receive time mapped to UTC (ClockMapper)
    double t_rx_sigma_ns = 0.0;          // the mapper's 1σ at t_rx
    hal::ApTsfTime t_tx_ap;              // transmit time in the AP clock
    std::optional<double> tx_sigma_ns;   // overrides the config (e.g. 1 µs TSF: 1000/√12)
    std::optional<double> range_m;       // propagation distance, when both ends are known
    double range_sigma_m = 0.0;          // its 1σ (fix and AP covariances on the line of sight)
};

// A beacon's timing from a decoded beacon and the device's clock mapping: the
// vendor IE's ns transmit time when present, else the 1 µs TSF (quantisation
// σ = 1000/√12 ns). Empty when the mapping cannot place t_rx.
std::optional<BeaconTiming> beacon_timing(const hal::WifiBeacon& beacon,
                                          const ClockMapping& mapping);

enum class SyncOutcome : std::uint8_t {
    Started,      // first beacon, or a restart (gap, resync, after repeated gating)
    Updated,
    Gated,        // innovation over the gate: not used
    OutOfOrder,   // older than the filter's time: not used
};
const char* to_string(SyncOutcome o);

struct ApClockState {
    hal::UtcTime t_utc;                 // the state's epoch
    std::int64_t offset_ns = 0;         // UTC − AP clock, whole ns
    double offset_frac_ns = 0.0;        // sub-ns remainder
    double rate_ppb = 0.0;
    Eigen::Matrix2d cov_ns_ppb = Eigen::Matrix2d::Zero();
    bool includes_propagation = true;   // offset also holds d/c (the AP's range was unknown)
    std::uint64_t updates_since_start = 0;
    // The 1σ (ns) of the propagation d/c the latest update took out: the
    // device's GNSS fix error on the line of sight, correlated over tens of
    // seconds, which the filter (white measurement noise) averages away but
    // the offset keeps. A range from this state adds it.
    double propagation_sigma_ns = 0.0;

    double offset_sigma_ns() const;
    double rate_sigma_ppb() const;
};

// The offset predicted to another time: whole_ns + frac_ns, with its 1σ.
struct OffsetAt {
    std::int64_t whole_ns = 0;
    double frac_ns = 0.0;
    double sigma_ns = 0.0;
};
// Extrapolates with the rate; the variance grows by the state covariance and
// the clock's process noise over |t − state.t_utc|.
OffsetAt offset_at(const ApClockState& state, hal::UtcTime t, const ClockNoise& noise);

struct SyncCounters {
    std::uint64_t beacons = 0;
    std::uint64_t updates = 0;
    std::uint64_t gated = 0;
    std::uint64_t out_of_order = 0;
    std::uint64_t restarts = 0;         // every Started after the first
    std::uint64_t resyncs = 0;          // restarts from resync_interval_s or request_resync()
    std::uint64_t gap_restarts = 0;
    std::uint64_t gated_restarts = 0;
};

// The measurement model, exposed for the Jacobian tests.
namespace sync_model {
// y_ns predicted from the state (offset) and the propagation time.
double measurement(const Eigen::Vector2d& x, double range_m);
Eigen::RowVector2d measurement_jacobian();
// Measurement variance (ns²): receive time, transmit time, range.
double measurement_variance(double t_rx_sigma_ns, double tx_sigma_ns, double range_sigma_m);
}  // namespace sync_model

class ApClockSync {
public:
    explicit ApClockSync(ApClockSyncConfig config = {});

    SyncOutcome on_beacon(const BeaconTiming& beacon);
    void request_resync() { resync_requested_ = true; }  // the next beacon restarts

    std::optional<ApClockState> state() const;
    // The UTC time at which the AP clock read t_ap, with its 1σ (uses the
    // state; meaningful for locating only when !includes_propagation).
    std::optional<MappedTime> ap_to_utc(hal::ApTsfTime t_ap) const;
    // Overlapping ADEV of the AP clock phase over the latest run of evenly
    // spaced samples (the measured offsets; white PM from the timing noise
    // dominates the shortest τ).
    std::vector<allan::AdevPoint> allan_report() const;
    const SyncCounters& counters() const { return counters_; }
    const ApClockSyncConfig& config() const { return config_; }

private:
    void start(hal::UtcTime t, std::int64_t y_ns, double r_ns2, bool propagation_known);
    void predict_to(hal::UtcTime t);
    bool update(double innovation_ns, double r_ns2);
    void record_phase(hal::UtcTime t, std::int64_t y_ns, double y_frac_ns);
    bool needs_restart(hal::UtcTime t);

    ApClockSyncConfig config_;
    SyncCounters counters_;
    bool started_ = false;
    bool resync_requested_ = false;
    bool propagation_known_ = false;
    hal::UtcTime t_k_;                // filter epoch
    hal::UtcTime t_start_;            // last (re)start, for resync_interval_s
    std::int64_t anchor_ns_ = 0;      // offset = anchor_ns_ + x_(0)
    Eigen::Vector2d x_ = Eigen::Vector2d::Zero();
    Eigen::Matrix2d p_ = Eigen::Matrix2d::Zero();
    std::uint64_t updates_since_start_ = 0;
    double propagation_sigma_ns_ = 0.0;  // of the latest start or update
    int consecutive_gated_ = 0;
    bool rate_known_ = false;
    struct PhaseSample {
        hal::UtcTime t;
        std::int64_t y_ns;
        double y_frac_ns;
    };
    std::deque<PhaseSample> phase_;
};

}  // namespace seampos::engine
