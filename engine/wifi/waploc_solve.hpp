// engine/wifi/waploc_solve: the single-window AP solve of waploc: the
// observations and references it takes, its configuration, the priors a
// closed window hands on, the pseudorange model and its solution (thesis
// §4.4, eq 4.1-4.3). ApLocator (waploc.hpp) keeps the window state around it;
// waploc_problem.hpp builds the solve's problem from these types.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "engine/wifi/locate_common.hpp"
#include "engine/wifi/sync.hpp"
#include "hal/time.hpp"

namespace seampos::engine {

// One beacon heard at a known (GNSS-fixed) receiver position.
struct ApObservation {
    std::string device;                  // references never merge across devices
    hal::UtcTime t_rx_utc;               // receive time mapped to UTC
    double t_rx_sigma_ns = 0.0;          // the mapper's 1σ
    hal::ApTsfTime t_tx_ap;              // transmit time in the AP clock
    double tx_sigma_ns = 1.0;            // its 1σ (1000/√12 for a 1 µs TSF)
    Eigen::Vector3d rx_enu_m = Eigen::Vector3d::Zero();            // the fix
    Eigen::Matrix3d rx_cov_enu_m2 = Eigen::Matrix3d::Identity();   // its covariance
    // The fix epoch: observations of one device with the same epoch share one
    // reference. Without it, observations within merge_radius_m share one.
    std::optional<hal::UtcTime> reference_utc;
    // Where the receiver was relative to the fix (the motion between fixes,
    // interpolated): the model uses rx_enu_m + rx_offset_m, the error stays common.
    Eigen::Vector3d rx_offset_m = Eigen::Vector3d::Zero();
};

enum class ReferencePolicy : std::uint8_t {
    KeepFirst,      // the first max_references positions, later ones ignored (thesis Tests 1-2)
    ReplaceByHdop,  // dynamic replacement: a new position replaces one only if HDOP improves
};

// At most this many reference positions per window (the solver's state has an
// offset per reference; fixed-capacity Eigen types).
inline constexpr std::size_t kMaxApReferences = 32;

struct ApLocatorConfig {
    std::size_t max_references = 8;      // clamped to [1, kMaxApReferences]
    ReferencePolicy policy = ReferencePolicy::ReplaceByHdop;
    std::size_t max_pseudoranges_per_reference = 16;  // the latest ones are kept
    double merge_radius_m = 0.5;         // same device within this: the same reference position
    double min_reference_spacing_m = 0.0;  // closer (but beyond merge) to a reference: dropped
    double clock_window_s = 0.0;         // > 0: a fresh clock model every this many s (Tests 3-4: 10)
    double max_prior_hdop = 4.0;         // a window closes only with a solution this good
    double min_prior_rival_gap = 4.5;    // ... whose rival minima (the mirror) cost this much more
    double min_cross_spread_m = 2.0;     // (and, without a prior, references this far off their line,
    double max_prior_curvature = 1.0;    // and ranges near linear over its σ: σ_h²/(2·d) ≤ this × residual RMS)...
    double max_window_factor = 3.0;      // ...or, keep-first only, this many clock_window_s after its set filled
    bool allow_3d = false;               // solve the AP height too when the geometry allows
    double min_vertical_spread_m = 3.0;  // reference heights must span this for 3D
    double assumed_up_m = 0.0;           // 2D: AP height relative to the references' mean height
    double assumed_up_sigma_m = 3.0;     // its 1σ, reported in cov_enu_m2
    // The AP oscillator: each reference gets an offset state whose prior is this
    // clock's wander between the references' epochs (plus the fix's error along
    // the line of sight); a zero ClockNoise is the straight-line clock.
    ClockNoise clock = kApClockNoise;
    // One device's GNSS fix errors are correlated over this many seconds
    // (exp(−|Δt|/τ) between its references; 0: independent): multipath and the
    // atmosphere change slowly. 20 s is the simulator's default (docs/waploc.md).
    double fix_error_correlation_s = 20.0;
    // A closing clock window hands on its clock (b0, b1) with its position,
    // carried to the next window's start with `clock`'s wander; false: each
    // window learns its clock afresh (docs/waploc.md "Clock windows").
    bool carry_clock = true;
    RobustLoss loss = RobustLoss::Cauchy;
    RobustTuning robust;                 // Huber k, Cauchy c (in σ)
    double outlier_sigma = 3.0;          // |residual| above this many σ at the solution: outlier
    int max_iterations = 50;
    double tolerance_m = 1e-4;           // step size at convergence

    bool operator==(const ApLocatorConfig&) const = default;
};

// Devices whose fix errors a window hands on to the next (the latest ones).
inline constexpr std::size_t kMaxCarriedFixErrors = 4;
inline constexpr int kMaxApPriorDim = 5 + 3 * static_cast<int>(kMaxCarriedFixErrors);
using ApPriorVec = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxApPriorDim, 1>;
using ApPriorMat = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxApPriorDim, kMaxApPriorDim>;

// One device's GNSS fix error at its last reference epoch of the window a
// prior comes from, as z in e = L·z (L the Cholesky factor of that fix's
// covariance; z ~ N(0, I) before any data).
struct ApCarriedFixError {
    std::string device;
    hal::UtcTime epoch;
};

// The AP clock a closed window hands on: b0 = c·(UTC − AP clock − anchor_ns)
// at epoch and the rate b1 (m, m/s), rows 3-4 of the prior's joint. The
// next window carries it to its start through the clock's two-state model
// (engine/time's clock_model), so a clock the data pinned is not learnt
// afresh every window. usable = false: the next window's first pseudorange
// contradicted it (a clock stepped or restarted), and it is left out.
struct ApCarriedClock {
    hal::UtcTime epoch;
    std::int64_t anchor_ns = 0;
    bool usable = true;
};

struct ApPositionPrior {
    Eigen::Vector3d enu_m = Eigen::Vector3d::Zero();
    Eigen::Matrix3d cov_m2 = Eigen::Matrix3d::Identity();
    bool three_d = false;  // false: only the east/north block carries information
    // A closed clock window's posterior also holds its devices' fix errors at its
    // end, jointly with the position: they drift slowly (fix_error_correlation_s),
    // so the next window's fixes share part of them and the window's position
    // error with them. joint_mean = [enu_m, (b0, b1 with a clock), z_1, z_2, ...];
    // joint_cov over the same. No clock and no fix_errors: the position alone (enu_m, cov_m2).
    std::vector<ApCarriedFixError> fix_errors;
    ApPriorVec joint_mean;
    ApPriorMat joint_cov;
    std::optional<ApCarriedClock> clock = std::nullopt;
    // A closed clock window's posterior (not a stored map entry): it holds what a
    // set-once clock's offset prior said, which the next window must not count again.
    bool from_closed_window = false;
};

// A prior on the AP clock's offset from UTC, for an AP whose clock is set to
// UTC (PTP or GNSS at the AP). correlation_s = 0: set once, UTC − AP clock =
// utc_minus_ap_ns ± sigma_ns at the window's start, the oscillator wandering
// freely after (the offsets' random walk). correlation_s > 0: held by a servo,
// the departure from utc_minus_ap_ns is stationary, Gauss-Markov with this σ
// and time constant; the line b0 + b1·t is then known and the offsets carry
// the whole clock error (docs/waploc.md "UTC-synced AP clocks").
struct ApOffsetPrior {
    double utc_minus_ap_ns = 0.0;
    double sigma_ns = 0.0;  // ≤ 0: no prior
    double correlation_s = 0.0;
    // A set-once clock that copies a reference every copy_interval_s (0: once)
    // steps back onto it at each copy: between copies it departs from it by
    // the copy's error (copy_sigma_ns) and its own white FM since. Offsets of
    // references Δt apart share those by (1 − Δt/T)₊ and (1 − Δt/T)²₊, their
    // means over the copies' unknown phase (docs/waploc.md). In every window.
    double copy_interval_s = 0.0;
    double copy_sigma_ns = 0.0;
};
inline bool has_offset_prior(const std::optional<ApOffsetPrior>& p) { return p && p->sigma_ns > 0.0; }
inline bool held_clock(const std::optional<ApOffsetPrior>& p) { return has_offset_prior(p) && p->correlation_s > 0.0; }

// A re-copied clock's departure from its reference shared by two instants dt_s
// apart (ns²; at 0 its variance): copy_sigma²·(1 − |dt|/T)₊ + h0/2·T/2·(1 − |dt|/T)²₊.
double copy_departure_cov_ns2(const ApOffsetPrior& prior, const ClockNoise& clock, double dt_s);

// The solution of one AP.
struct ApSolution {
    bool valid = false;
    bool three_d = false;
    Eigen::Vector3d ap_enu_m = Eigen::Vector3d::Zero();
    Eigen::Matrix3d cov_enu_m2 = Eigen::Matrix3d::Zero();   // 2D: up variance assumed
    Eigen::Matrix4d cov_state = Eigen::Matrix4d::Zero();    // [east, north, b0, b1] (m², m²/s, m²/s²)
    // Clock: b(t) = b0_m + b1_mps·(t − t0) is c × (UTC − AP clock − bias_anchor_ns).
    hal::UtcTime t0_utc;
    std::int64_t bias_anchor_ns = 0;
    double b0_m = 0.0;
    double b1_mps = 0.0;
    // A servo-held clock's error about that line (its Gauss-Markov variance),
    // which a range from this fit must add; 0 otherwise.
    double clock_error_var_m2 = 0.0;
    double hdop = 0.0;                   // geometry only: unit-σ (HᵀH)⁻¹, H rows [losᵀ(e,n), 1]
    double residual_rms_m = 0.0;         // unweighted, all pseudoranges of the window
    std::size_t reference_count = 0;
    std::size_t pseudorange_count = 0;
    std::size_t outlier_count = 0;
    int iterations = 0;
    bool converged = false;
    bool used_prior = false;             // a previous window's position entered as a prior
    double cost = 0.0;                   // final robust cost (Σρ(r/σ) + prior term)
    double cross_spread_m = 0.0;         // RMS spread of the references across their main line
    // Cost of the best rival minimum (another start that converged outside the 99 % ellipse,
    // e.g. the mirror image across a straight walk) minus this one's; +inf
    // when every start found this solution. Small: the data cannot tell them apart.
    double rival_cost_gap = std::numeric_limits<double>::infinity();
    // With clock windows and correlated fix errors: what this solution hands
    // the next window (the position jointly with the devices' fix errors).
    std::optional<ApPositionPrior> next_window_prior;
    // The set-once clock's offset prior this window took on b0, if it took one
    // (engine/shared_clock divides it out to learn what the data alone say).
    std::optional<ApOffsetPrior> set_once_offset_prior;

    // UTC − AP clock at t in ns (whole + fraction), from the fitted clock model.
    double offset_rel_ns(hal::UtcTime t) const;  // relative to bias_anchor_ns
};

struct ApLocatorCounters {
    std::uint64_t observations = 0;
    std::uint64_t references_added = 0;
    std::uint64_t references_replaced = 0;
    std::uint64_t references_declined = 0;  // would not have improved HDOP / policy full
    std::uint64_t too_close = 0;            // within min_reference_spacing_m of a reference
    std::uint64_t windows = 0;
    std::uint64_t solves = 0;
    std::uint64_t failed_solves = 0;
    std::uint64_t clock_carries_dropped = 0;  // a carried clock the next window's first pseudorange contradicted
};

// The pseudorange model and its Jacobian, for the tests. State 2D: [e, n, b0, b1]
// with the AP height fixed at ap_up_m; 3D: [e, n, u, b0, b1]. t_s = t − t0.
namespace waploc_model {
double pseudorange(const Eigen::Vector4d& x, double ap_up_m, const Eigen::Vector3d& rx_m, double t_s);
Eigen::RowVector4d jacobian(const Eigen::Vector4d& x, double ap_up_m, const Eigen::Vector3d& rx_m,
                            double t_s);
using State3 = Eigen::Matrix<double, 5, 1>;
double pseudorange3(const State3& x, const Eigen::Vector3d& rx_m, double t_s);
Eigen::Matrix<double, 1, 5> jacobian3(const State3& x, const Eigen::Vector3d& rx_m, double t_s);
}  // namespace waploc_model

// A window's pseudorange, relative to the window's anchor so doubles stay small.
struct ApPseudorange {
    hal::UtcTime t_rx_utc;
    double p_rel_m = 0.0;         // c·((T_rx − t_tx) − anchor_ns)
    double timing_var_m2 = 0.0;   // c²·(σ_rx² + σ_tx²)
    Eigen::Vector3d rx_offset_m = Eigen::Vector3d::Zero();  // receiver − reference position
};

// One reference position (one GNSS fix of one device) and the pseudoranges taken there.
struct ApReference {
    std::string device;
    std::optional<hal::UtcTime> epoch_utc;  // the fix epoch, when the observations named one
    Eigen::Vector3d rx_enu_m = Eigen::Vector3d::Zero();
    Eigen::Matrix3d rx_cov_enu_m2 = Eigen::Matrix3d::Identity();
    std::vector<ApPseudorange> pseudoranges;
};


struct ApDriftPrior {
    double b1_mps = 0.0;
    double sigma_mps = 0.0;
};


struct ApSolveInput {
    std::vector<ApReference> references;
    hal::UtcTime t0_utc;                    // the window's epoch (t in b1·(t − t0))
    std::int64_t anchor_ns = 0;             // the window's anchor of T_rx − t_tx
    std::optional<ApPositionPrior> prior;
    std::optional<ApDriftPrior> drift;
    std::optional<ApOffsetPrior> offset;
    std::optional<Eigen::Vector3d> initial_ap_m;  // else the references' centroid
    bool explore_starts = true;             // LM also from both sides of the walk, near and far
};

// Whether a window's b0 takes a set-once clock's offset prior: not after a
// closed window, whose posterior holds that prior already (the clock and its
// offset from UTC run on into this window).
bool takes_set_once_offset_prior(const ApSolveInput& input);

// One robust LM solve of a window (what ApLocator runs on every change).
ApSolution solve_ap(const ApSolveInput& input, const ApLocatorConfig& config);

}  // namespace seampos::engine
