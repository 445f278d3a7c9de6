#include "engine/wifi/waploc.hpp"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <string_view>

#include "engine/estimation/crlb.hpp"
#include "engine/estimation/least_squares.hpp"
#include "engine/wifi/sync.hpp"
#include "engine/wifi/waploc_problem.hpp"

namespace seampos::engine {

namespace {

using waploc_detail::Problem;
using waploc_detail::ap_position;

// b0, b1 by linear least squares with the position held at ap (the start of
// LM); with a drift prior b1 is taken from it and only b0 is fitted. The
// offsets start at zero.
template <int N>
void init_clock(const Problem<N>& pb, const Eigen::Vector3d& ap, typename Problem<N>::Vec& x,
                const std::optional<ApDriftPrior>& drift) {
    Eigen::Matrix2d a = Eigen::Matrix2d::Zero();
    Eigen::Vector2d g = Eigen::Vector2d::Zero();
    for (const auto& r : pb.rows) {
        const Eigen::Vector2d j(1.0, r.t_s);
        a += j * j.transpose();
        g += j * (r.p_m - (r.rx - ap).norm());
    }
    if (a(0, 0) <= 0.0) return;
    Eigen::Vector2d b(g(0) / a(0, 0), 0.0);
    const double det = a.determinant();
    if (drift) {
        b << (g(0) - a(0, 1) * drift->b1_mps) / a(0, 0), drift->b1_mps;
    } else if (det > 1e-9 * a(0, 0) * a(0, 0)) {
        b = a.ldlt().solve(g);
    }
    x(N - 2) = b(0);
    x(N - 1) = b(1);
}


template <int N>
void fill_solution(const Problem<N>& pb, const typename Problem<N>::Vec& x, RobustLoss loss,
                   const ApLocatorConfig& config, ApSolution& out) {
    const auto cov_or = solution_covariance(pb, x, loss);
    if (!cov_or) {
        out.valid = false;
        return;
    }
    const typename Problem<N>::Mat& cov = *cov_or;
    out.ap_enu_m = pb.ap_of(x);
    out.b0_m = x(N - 2);
    out.b1_mps = x(N - 1);
    constexpr int kP = Problem<N>::kPos;
    const std::array<int, 4> idx{0, 1, N - 2, N - 1};
    for (int i = 0; i < 4; ++i)
        for (int j = 0; j < 4; ++j) out.cov_state(i, j) = cov(idx[static_cast<std::size_t>(i)], idx[static_cast<std::size_t>(j)]);
    out.cov_enu_m2.setZero();
    out.cov_enu_m2.topLeftCorner(kP, kP) = cov.template topLeftCorner<kP, kP>();
    if (kP == 2) out.cov_enu_m2(2, 2) = config.assumed_up_sigma_m * config.assumed_up_sigma_m;
    double sum2 = 0.0;
    std::size_t outliers = 0;
    for (const auto& r : pb.rows) {
        const double res = r.p_m - pb.predict(x, r);
        sum2 += res * res;
        if (std::abs(res) > config.outlier_sigma * std::sqrt(r.var_m2)) ++outliers;
    }
    out.residual_rms_m = pb.rows.empty() ? 0.0 : std::sqrt(sum2 / static_cast<double>(pb.rows.size()));
    out.outlier_count = outliers;
    out.pseudorange_count = pb.rows.size();
    out.three_d = kP == 3;
    out.valid = x.allFinite();
}

template <int N>
ApSolution solve_from(const Problem<N>& pb, const ApSolveInput& in, const ApLocatorConfig& config,
                      const Eigen::Vector3d& start, typename Problem<N>::Vec& x_out) {
    typename Problem<N>::Vec x = Problem<N>::Vec::Zero(pb.size());
    for (int k = 0; k < Problem<N>::kPos; ++k) x(k) = start(k);
    init_clock<N>(pb, pb.ap_of(x), x, in.drift);
    ApSolution out;
    const LmResult lm = robust_levenberg_marquardt(pb, config.loss, x,
                                                   {config.max_iterations, config.tolerance_m, Problem<N>::kPos});
    out.iterations = lm.iterations;
    out.converged = lm.converged;
    fill_solution<N>(pb, x, config.loss, config, out);
    out.cost = pb.cost(x, config.loss);
    x_out = x;
    return out;
}


using Line = ReferenceLine;

// Where LM starts: the warm start (or the prior, or the centroid) and its
// mirror image across the references' main line, the other minimum a
// near-straight walk always has. Until a solution has been decisive
// (explore_starts), also points on both sides of the line at a near and a far
// distance: the centroid lies on the walk, where the pseudorange surface has
// spurious minima right beside the references.
std::vector<Eigen::Vector3d> lm_starts(const ApSolveInput& in, const Line& line, double ap_up_m) {
    Eigen::Vector3d start(line.centre.x(), line.centre.y(), ap_up_m);
    start += Eigen::Vector3d(1.0, 1.0, 0.0);  // off the centroid: it may be a reference
    if (in.initial_ap_m) {
        start = *in.initial_ap_m;
    } else if (in.prior) {
        start = in.prior->enu_m;
    }
    std::vector<Eigen::Vector3d> starts{start};
    if (in.prior) return starts;
    const Eigen::Vector2d d = start.head<2>() - line.centre;
    const Eigen::Vector2d along = line.dir * line.dir.dot(d);
    const Eigen::Vector2d mirrored = line.centre + along - (d - along);
    starts.emplace_back(mirrored.x(), mirrored.y(), start.z());
    if (in.explore_starts || (d - along).norm() < 1.0) {
        const Eigen::Vector2d perp(-line.dir.y(), line.dir.x());
        for (double dist : {15.0, 45.0}) {
            for (double side : {-1.0, 1.0}) {
                const Eigen::Vector2d p = line.centre + side * dist * perp;
                starts.emplace_back(p.x(), p.y(), start.z());
            }
        }
    }
    return starts;
}

// The winner's next_window_prior, at its state with its final robust weights.
template <int N>
void hand_on(const Problem<N>& pb, const typename Problem<N>::Vec& x, const ApLocatorConfig& config, ApSolution& out) {
    // The winner's fill_solution inverted this same matrix, so it is regular.
    const auto cov = solution_covariance(pb, x, config.loss);
    if (!cov) return;
    out.next_window_prior = waploc_detail::next_window_prior<N>(pb, x, *cov, out, config.fix_error_correlation_s);
}

// LM from every start; the lowest robust cost wins.
template <int N>
ApSolution solve_n(const ApSolveInput& in, const ApLocatorConfig& config, double ap_up_m) {
    const Problem<N> pb = waploc_detail::build_problem<N>(in, config, ap_up_m);
    std::vector<Eigen::Vector3d> positions;
    for (const auto& r : in.references) positions.push_back(r.rx_enu_m);
    const Line line = reference_line(positions);
    const std::vector<Eigen::Vector3d> starts = lm_starts(in, line, ap_up_m);
    std::vector<ApSolution> found;
    std::size_t best = 0;
    typename Problem<N>::Vec best_x;  // the winner's full state, for the hand-on
    for (const auto& s0 : starts) {
        typename Problem<N>::Vec x;
        ApSolution s = solve_from<N>(pb, in, config, s0, x);
        if (!s.valid) continue;
        if (found.empty() || s.cost < found[best].cost) {  // the first of equal costs wins
            best = found.size();
            best_x = x;
        }
        found.push_back(std::move(s));
    }
    if (found.empty()) return {};
    ApSolution out = found[best];
    if (config.clock_window_s > 0.0 && (config.fix_error_correlation_s > 0.0 || config.carry_clock)) {
        hand_on(pb, best_x, config, out);
    }
    out.cross_spread_m = line.cross_spread_m;
    // Another start that ended outside the winner's 99 % ellipse (χ²₂ 9.21) is
    // a rival minimum, not the same valley: the gap between their costs says
    // how decisively the data chose (a straight walk: its mirror image).
    const Eigen::Matrix2d cov = out.cov_enu_m2.topLeftCorner<2, 2>();
    const auto cov_ldlt = cov.ldlt();
    for (const auto& s : found) {
        const Eigen::Vector2d d = (s.ap_enu_m - out.ap_enu_m).head<2>();
        if (d.norm() > 1.0 && d.dot(cov_ldlt.solve(d)) > kChi2TwoDof99) {
            out.rival_cost_gap = std::min(out.rival_cost_gap, s.cost - out.cost);
        }
    }
    return out;
}

bool wants_3d(const ApSolveInput& in, const ApLocatorConfig& config) {
    if (!config.allow_3d || in.references.size() < 4) return false;
    double lo = std::numeric_limits<double>::infinity();
    double hi = -lo;
    for (const auto& r : in.references) {
        lo = std::min(lo, r.rx_enu_m.z());
        hi = std::max(hi, r.rx_enu_m.z());
    }
    return hi - lo >= config.min_vertical_spread_m;
}

// Enough independent equations: without a position prior, more than 2
// references (2D; 3 for 3D) and a pseudorange per unknown, one fewer with a
// drift prior and one fewer with an offset prior; with a position prior one
// reference suffices.
bool solvable(const ApSolveInput& in, bool three_d) {
    std::size_t m = 0;
    for (const auto& r : in.references) m += r.pseudoranges.size();
    const std::size_t unknowns = (three_d ? 5 : 4) - (in.drift ? 1 : 0) - (has_offset_prior(in.offset) ? 1 : 0);
    if (in.prior) return !in.references.empty() && m + 2 >= unknowns;
    return in.references.size() >= (three_d ? 4u : 3u) && m >= unknowns;
}

}  // namespace

namespace waploc_model {

double pseudorange(const Eigen::Vector4d& x, double ap_up_m, const Eigen::Vector3d& rx_m, double t_s) {
    return (rx_m - ap_position<4>(x, ap_up_m)).norm() + x(2) + x(3) * t_s;
}

Eigen::RowVector4d jacobian(const Eigen::Vector4d& x, double ap_up_m, const Eigen::Vector3d& rx_m,
                            double t_s) {
    const Eigen::Vector3d u = unit_from(ap_position<4>(x, ap_up_m), rx_m);
    return {-u(0), -u(1), 1.0, t_s};
}

double pseudorange3(const State3& x, const Eigen::Vector3d& rx_m, double t_s) {
    return (rx_m - x.head<3>()).norm() + x(3) + x(4) * t_s;
}

Eigen::Matrix<double, 1, 5> jacobian3(const State3& x, const Eigen::Vector3d& rx_m, double t_s) {
    const Eigen::Vector3d u = unit_from(x.head<3>(), rx_m);
    Eigen::Matrix<double, 1, 5> j;
    j << -u(0), -u(1), -u(2), 1.0, t_s;
    return j;
}

}  // namespace waploc_model

double ApSolution::offset_rel_ns(hal::UtcTime t) const {
    return (b0_m + b1_mps * hal::seconds_of(hal::to_ns(t) - hal::to_ns(t0_utc))) / kMPerNs;
}

// Two instants dt apart lie in one copy interval with probability (1 − dt/T)₊
// over the copies' phase; given that, the copy's error is common, and the
// wander since the copy common up to the earlier one, mean (T − dt)/2.
double copy_departure_cov_ns2(const ApOffsetPrior& prior, const ClockNoise& clock, double dt_s) {
    const double t_s = prior.copy_interval_s;
    if (!(t_s > 0.0)) return 0.0;
    const double same = std::max(0.0, 1.0 - std::abs(dt_s) / t_s);
    const double wander_ns2 = clock.h0 / 2.0 * t_s / 2.0 * 1e18;
    return prior.copy_sigma_ns * prior.copy_sigma_ns * same + wander_ns2 * same * same;
}

bool takes_set_once_offset_prior(const ApSolveInput& in) {
    return has_offset_prior(in.offset) && !held_clock(in.offset) && !(in.prior && in.prior->from_closed_window);
}

ApSolution solve_ap(const ApSolveInput& in, const ApLocatorConfig& config) {
    const bool three_d = wants_3d(in, config);
    ApSolution out;
    if (in.references.empty() || in.references.size() > kMaxApReferences || !solvable(in, three_d)) return out;
    double mean_up = 0.0;
    for (const auto& r : in.references) mean_up += r.rx_enu_m.z();
    mean_up /= static_cast<double>(in.references.size());
    const double ap_up_m = (in.prior && in.prior->three_d) ? in.prior->enu_m.z()
                                                           : mean_up + config.assumed_up_m;
    out = three_d ? solve_n<5>(in, config, ap_up_m) : solve_n<4>(in, config, ap_up_m);
    out.t0_utc = in.t0_utc;
    out.bias_anchor_ns = in.anchor_ns;
    out.reference_count = in.references.size();
    out.used_prior = in.prior.has_value();
    if (held_clock(in.offset)) {
        const double sigma_m = in.offset->sigma_ns * kMPerNs;
        out.clock_error_var_m2 = sigma_m * sigma_m;
    } else if (takes_set_once_offset_prior(in)) {
        out.set_once_offset_prior = in.offset;
    }
    std::vector<Eigen::Vector3d> pos;
    for (const auto& r : in.references) pos.push_back(r.rx_enu_m);
    out.hdop = waploc_hdop(pos, out.ap_enu_m);
    return out;
}

// ---- ApLocator ---------------------------------------------------------------

// A rival minimum this much costlier (χ² 50) is not coming back on a few more pseudoranges.
constexpr double kDecisiveCostGap = 25.0;
// A carried clock's gate: σ, and the farthest an AP's beacons are heard.
constexpr double kCarriedClockGateSigma = 5.0;
constexpr double kMaxBeaconRangeM = 1000.0;

ApLocator::ApLocator(ApLocatorConfig config) : config_(config) {
    config_.max_references = std::clamp<std::size_t>(config_.max_references, 1, kMaxApReferences);
}

void ApLocator::set_drift_prior(double b1_mps, double sigma_mps) {
    drift_prior_ = ApDriftPrior{b1_mps, sigma_mps};
}

std::vector<Eigen::Vector3d> ApLocator::reference_positions() const {
    std::vector<Eigen::Vector3d> out;
    out.reserve(refs_.size());
    for (const auto& r : refs_) out.push_back(r.rx_enu_m);
    return out;
}

// A fresh clock model: the window's references go, their information about
// the AP position stays as the prior (the solution already contains the
// previous prior, so nothing is counted twice).
// With a prior the window's solution is a posterior whatever its own
// geometry; without one it must stand on its own (HDOP, both sides of a line).
bool ApLocator::window_solution_good() const {
    if (!solution_.valid || !solution_.converged || solution_.t0_utc != t0_utc_) return false;
    if (prior_) return true;
    if (!linear_over_uncertainty()) return false;
    return solution_.hdop <= config_.max_prior_hdop && solution_.rival_cost_gap >= config_.min_prior_rival_gap &&
           solution_.cross_spread_m >= config_.min_cross_spread_m;
}

// A Gaussian handed on is linearised at this solution: it stands for the
// posterior only where the ranges are near linear over its 1σ ellipse. The
// second-order range term there, σ_h²/(2·d) at the nearest reference's
// distance d, must stay below the pseudoranges' own scatter (the residual
// RMS): beside a single walk a window with σ_h of 5-30 m, 15-40 m from the
// walk, handed on a prior that later windows could tighten but not move.
bool ApLocator::linear_over_uncertainty() const {
    double nearest_m = std::numeric_limits<double>::infinity();
    for (const auto& r : refs_) nearest_m = std::min(nearest_m, (r.rx_enu_m - solution_.ap_enu_m).head<2>().norm());
    const double var_h_m2 = solution_.cov_enu_m2(0, 0) + solution_.cov_enu_m2(1, 1);
    return var_h_m2 / (2.0 * nearest_m) <= config_.max_prior_curvature * solution_.residual_rms_m;
}

void ApLocator::start_new_window() {
    if (window_solution_good()) {
        prior_ = solution_.next_window_prior ? *solution_.next_window_prior
                                              : ApPositionPrior{solution_.ap_enu_m, solution_.cov_enu_m2, solution_.three_d, {}, {}, {}};
        prior_->from_closed_window = true;
    }
    refs_.clear();
    window_open_ = false;
}

// A window's first pseudorange is 0 in its own coordinates, so the carried
// clock's b0 there says the AP's range is −b0: a range outside [0, the
// farthest a beacon is heard] beyond 5σ is a clock that stepped (a TSF reset,
// an AP restarted, a re-synchronisation far off), and the next window learns
// its clock afresh rather than fight its data.
void ApLocator::check_carried_clock() {
    if (!prior_ || !prior_->clock || !prior_->clock->usable) return;
    if (const auto carried = waploc_detail::carried_offset(*prior_, t0_utc_, anchor_ns_, config_.clock)) {
        const double range_m = -carried->b0_m;
        const double slack_m = kCarriedClockGateSigma * std::sqrt(std::max(carried->var_m2, 0.0));
        if (range_m >= -slack_m && range_m <= kMaxBeaconRangeM + slack_m) return;
    }
    prior_->clock->usable = false;
    ++counters_.clock_carries_dropped;
}

// A window whose solution cannot be handed on yet (a short straight walk)
// stays open rather than handing on a prior it cannot support: with
// replacement its references keep improving, and the offsets follow the
// clock's wander however long it lasts. Keep-first's references never change
// once its set is full, so such a window restarts max_window_factor × its
// length after that. (Counted from the window's start, a set whose positions
// lie 30 m apart never filled in time: docs/waploc.md.)
void ApLocator::maybe_close_window(hal::UtcTime t) {
    if (!window_open_ || config_.clock_window_s <= 0.0) return;
    const double age_s = hal::seconds_of(t - t0_utc_);
    if (age_s <= config_.clock_window_s) return;
    const bool full = refs_.size() >= config_.max_references;
    const bool stuck = config_.policy == ReferencePolicy::KeepFirst && full &&
                       hal::seconds_of(t - full_since_) > config_.clock_window_s * config_.max_window_factor;
    if (window_solution_good() || stuck) {
        start_new_window();
    }
}

const ApSolution& ApLocator::add(const ApObservation& obs) {
    if (add_deferred(obs)) solve_pending();
    return solution_;
}

const ApSolution& ApLocator::solve_pending() {
    if (dirty_) solve();
    dirty_ = false;
    return solution_;
}

bool ApLocator::add_deferred(const ApObservation& obs) {
    ++counters_.observations;
    const hal::UtcTime t = obs.t_rx_utc;
    const std::int64_t t_ns = hal::to_ns(t);  // T_rx − t_tx crosses clocks: in integer ns
    maybe_close_window(t);
    if (!window_open_) {
        window_open_ = true;
        t0_utc_ = t;
        anchor_ns_ = t_ns - hal::to_ns(obs.t_tx_ap);
        ++counters_.windows;
        check_carried_clock();
    }
    const double var_ns2 = obs.t_rx_sigma_ns * obs.t_rx_sigma_ns + obs.tx_sigma_ns * obs.tx_sigma_ns;
    const ApPseudorange pr{t, static_cast<double>(t_ns - hal::to_ns(obs.t_tx_ap) - anchor_ns_) * kMPerNs,
                           var_ns2 * kMPerNs * kMPerNs, obs.rx_offset_m};
    const bool changed = place(obs, pr);
    dirty_ = dirty_ || changed;
    return changed;
}

bool ApLocator::place(const ApObservation& obs, const ApPseudorange& pr) {
    for (auto& r : refs_) {
        if (r.device != obs.device) continue;
        // The same fix epoch is the same reference; without epochs, the same place.
        const bool same = (obs.reference_utc && r.epoch_utc)
                              ? *obs.reference_utc == *r.epoch_utc
                              : (r.rx_enu_m - obs.rx_enu_m).norm() <= config_.merge_radius_m;
        if (same) {
            r.pseudoranges.push_back(pr);
            if (r.pseudoranges.size() > config_.max_pseudoranges_per_reference) {
                r.pseudoranges.erase(r.pseudoranges.begin());
            }
            return true;
        }
    }
    for (const auto& r : refs_) {
        if ((r.rx_enu_m - obs.rx_enu_m).norm() < config_.min_reference_spacing_m) {
            ++counters_.too_close;
            return false;
        }
    }
    return offer_reference({obs.device, obs.reference_utc, obs.rx_enu_m, obs.rx_cov_enu_m2, {pr}});
}

// Dynamic replacement (thesis §4.4.2): with the set full, the new position
// takes the place whose swap gives the lowest "HDOP", only if that is lower
// than the current one; so it never increases. The thesis's HDOP is geometry
// alone. Once there is a solution, ours is the full model's position bound at
// that solution (position_bound_m: the fixes' covariances, the timing, and the
// clock's wander between the references' epochs, so a position long before the
// others counts for less; geometric HDOP kept seven references from the first
// side of a square walk for minutes). Before that, geometric HDOP.
bool ApLocator::offer_reference(ApReference ref) {
    if (keep_first_declines(ref)) {
        ++counters_.references_declined;
        return false;
    }
    if (refs_.size() < config_.max_references) {
        refs_.push_back(std::move(ref));
        ++counters_.references_added;
        if (refs_.size() == config_.max_references) full_since_ = refs_.back().pseudoranges.front().t_rx_utc;
        return true;
    }
    if (config_.policy == ReferencePolicy::KeepFirst || refs_.empty()) {
        ++counters_.references_declined;
        return false;
    }
    return replace_by_hdop(std::move(ref));
}

// Keep-first keeps its set for good, so the third position must spread the
// three across their main line (else the AP's side of that line is never
// resolved), by the same RMS measure the window and located rules read: a
// set that can never pass them is no set to keep.
bool ApLocator::keep_first_declines(const ApReference& ref) const {
    if (config_.policy != ReferencePolicy::KeepFirst || refs_.size() != 2) return false;
    auto positions = reference_positions();
    positions.push_back(ref.rx_enu_m);
    return reference_line(positions).cross_spread_m < config_.min_cross_spread_m;
}

bool ApLocator::replace_by_hdop(ApReference ref) {
    const auto best_i =
        solution_.valid ? bound_replacement(ref) : hdop_replacement(reference_positions(), ref.rx_enu_m, std::nullopt);
    if (!best_i) {
        ++counters_.references_declined;
        return false;
    }
    refs_[*best_i] = std::move(ref);
    ++counters_.references_replaced;
    return true;
}

// The reference whose swap for `ref` lowers the position bound at the current
// solution the most; nullopt when no swap lowers it.
std::optional<std::size_t> ApLocator::bound_replacement(ApReference& ref) {
    const auto current = position_bound_m(solution_.ap_enu_m);
    double best = current ? *current : std::numeric_limits<double>::infinity();
    std::size_t best_i = refs_.size();
    for (std::size_t i = 0; i < refs_.size(); ++i) {
        std::swap(refs_[i], ref);  // try the swap in place; swapped back below
        const auto bound = position_bound_m(solution_.ap_enu_m);
        std::swap(refs_[i], ref);
        if (bound && *bound < best) {
            best = *bound;
            best_i = i;
        }
    }
    if (best_i == refs_.size()) return std::nullopt;
    return best_i;
}

ApSolveInput ApLocator::window_input() const {
    ApSolveInput in;
    in.references = refs_;
    in.t0_utc = t0_utc_;
    in.anchor_ns = anchor_ns_;
    in.prior = prior_;
    in.drift = drift_prior_;
    in.offset = offset_prior_;
    return in;
}

void ApLocator::solve() {
    ApSolveInput in = window_input();
    if (solution_.valid) in.initial_ap_m = solution_.ap_enu_m;  // warm start
    // Keep exploring other starts until a solution has beaten every rival clearly.
    in.explore_starts = !solution_.valid || solution_.rival_cost_gap < kDecisiveCostGap;
    ++counters_.solves;
    ApSolution s = solve_ap(in, config_);
    if (!s.valid) {
        ++counters_.failed_solves;
        // Keep the last good solution; a later pseudorange may make this window solvable.
        return;
    }
    solution_ = std::move(s);
}

void ApLocator::set_position_prior(const ApPositionPrior& prior) {
    prior_ = prior;
    if (solution_.valid) return;
    // Until a window solves, the stored position is the answer (no clock yet).
    solution_.valid = true;
    solution_.ap_enu_m = prior.enu_m;
    solution_.cov_enu_m2 = prior.cov_m2;
    solution_.used_prior = true;
}

std::optional<double> ApLocator::position_bound_m(const Eigen::Vector3d& ap_true_enu_m) const {
    if (refs_.empty() || refs_.size() > kMaxApReferences) return std::nullopt;
    const ApSolveInput in = window_input();
    // The Fisher information at the truth: no robust down-weighting (the
    // bound is for the Gaussian model), the solver's variances and columns.
    const Problem<4> pb = waploc_detail::build_problem<4>(in, config_, ap_true_enu_m.z());
    Problem<4>::Vec x = Problem<4>::Vec::Zero(pb.size());
    x.head<4>() << ap_true_enu_m.x(), ap_true_enu_m.y(), solution_.b0_m, solution_.b1_mps;
    const auto cov = solution_covariance(pb, x, RobustLoss::None);
    if (!cov) return std::nullopt;
    return std::sqrt((*cov)(0, 0) + (*cov)(1, 1));
}

}  // namespace seampos::engine
