// engine/waploc: locating one access point from pseudoranges taken where a
// device had a GNSS fix (thesis §4.4, eq 4.1-4.3, App A.3), jointly with the
// AP clock's bias and drift:
//     p_i = c·(T_rx,i − t_tx,i) = ‖x_rx,i − x_ap‖ + b0 + b1·(t_i − t0) + n_i
// T_rx in UTC (the device's ClockMapper), t_tx in the AP clock. Weighted,
// robust (IRLS Huber then Cauchy) Levenberg-Marquardt with fixed-size Eigen
// types; reference positions selected by HDOP ("dynamic replacement"); clock
// windows with the previous window's position carried as a prior (continual
// refinement). Pure and deterministic; see docs/waploc.md.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "engine/wifi/locate_common.hpp"
#include "engine/wifi/sync.hpp"
#include "engine/wifi/waploc_solve.hpp"
#include "hal/time.hpp"

namespace seampos::engine {

class ApLocator {
public:
    explicit ApLocator(ApLocatorConfig config = {});

    // Adds one pseudorange and re-solves when the reference set changed or the
    // pseudorange joined an existing reference. Returns the current solution.
    const ApSolution& add(const ApObservation& obs);
    // Adds without solving (batches: many pseudoranges, one solve); true when
    // the reference set or a reference's pseudoranges changed.
    bool add_deferred(const ApObservation& obs);
    // Solves when something was added since the last solve.
    const ApSolution& solve_pending();
    // A prior on the clock drift (e.g. from engine/sync's rate: b1 = c·rate),
    // used in the current and later windows until cleared.
    void set_drift_prior(double b1_mps, double sigma_mps);
    void clear_drift_prior() { drift_prior_.reset(); }
    // A prior on the clock's offset from UTC (a UTC-disciplined AP), used in
    // the current and later windows until cleared.
    void set_offset_prior(const ApOffsetPrior& prior) { offset_prior_ = prior; }
    void clear_offset_prior() { offset_prior_.reset(); }
    // The open window's anchor of T_rx − t_tx (its first observation's), if a
    // window is open: how far the AP clock is from UTC, propagation included.
    std::optional<std::int64_t> window_anchor_ns() const {
        return window_open_ ? std::optional<std::int64_t>(anchor_ns_) : std::nullopt;
    }
    // The open window's start (t0), if a window is open.
    std::optional<hal::UtcTime> window_start() const {
        return window_open_ ? std::optional<hal::UtcTime>(t0_utc_) : std::nullopt;
    }
    void start_new_window();  // on demand (e.g. a requested AP re-sync)
    // A known position (e.g. a stored map entry) as the prior of the current and
    // later windows; the solution reports it until a window solves.
    void set_position_prior(const ApPositionPrior& prior);
    // The Cramér-Rao bound on the AP's horizontal position for the current
    // window's references and prior, at the true position: √(trace of the
    // east/north block of (HᵀWH + prior)⁻¹) with the solver's weights and clock
    // columns. nullopt without references or when singular.
    std::optional<double> position_bound_m(const Eigen::Vector3d& ap_true_enu_m) const;

    const ApSolution& solution() const { return solution_; }
    const ApLocatorCounters& counters() const { return counters_; }
    const ApLocatorConfig& config() const { return config_; }
    std::vector<Eigen::Vector3d> reference_positions() const;
    const std::vector<ApReference>& references() const { return refs_; }

private:
    void maybe_close_window(hal::UtcTime t);
    void check_carried_clock();
    bool window_solution_good() const;
    bool linear_over_uncertainty() const;
    bool place(const ApObservation& obs, const ApPseudorange& pr);
    bool offer_reference(ApReference ref);
    bool keep_first_declines(const ApReference& ref) const;
    bool replace_by_hdop(ApReference ref);
    std::optional<std::size_t> bound_replacement(ApReference& ref);
    void solve();
    ApSolveInput window_input() const;

    ApLocatorConfig config_;
    ApLocatorCounters counters_;
    ApSolution solution_;
    std::vector<ApReference> refs_;
    std::optional<ApPositionPrior> prior_;
    std::optional<ApDriftPrior> drift_prior_;
    std::optional<ApOffsetPrior> offset_prior_;
    bool window_open_ = false;
    hal::UtcTime t0_utc_;
    hal::UtcTime full_since_;  // keep-first: when the window's set filled
    std::int64_t anchor_ns_ = 0;
    bool dirty_ = false;
};

}  // namespace seampos::engine
