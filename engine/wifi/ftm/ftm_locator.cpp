#include "engine/wifi/ftm/ftm_locator.hpp"

// GCC 12 reports a false -Wnull-dereference on writes into freshly allocated
// dynamic Eigen vectors (the state is 2 + devices long, so it is dynamic here).
#pragma GCC diagnostic ignored "-Wnull-dereference"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>

#include "engine/estimation/least_squares.hpp"
#include "engine/wifi/waploc.hpp"

namespace seampos::engine {

namespace {

using Loss = RobustLoss;

double weight(Loss loss, double u, const FtmLocatorConfig& c) { return robust_weight(loss, u, c.robust); }
double rho(Loss loss, double u, const FtmLocatorConfig& c) { return robust_rho(loss, u, c.robust); }

// The weighted robust least-squares problem over all references. The state
// size is 2 + devices, so it is dynamic (a handful of columns).
struct Problem {
    using Vec = Eigen::VectorXd;
    using Mat = Eigen::MatrixXd;
    struct Row {
        Eigen::Vector3d rx;
        Eigen::Matrix3d rx_cov;  // scaled by its range count and correlated fixes: one fix error counts once
        double r_m;
        double var_m2;
        int k;                   // bias index
    };
    std::vector<Row> rows;
    std::vector<std::string> devices;
    double ap_up_m = 0.0;
    Eigen::MatrixXd prior_info;
    Eigen::VectorXd prior_mean;
    const FtmLocatorConfig* config = nullptr;

    int size() const { return 2 + static_cast<int>(devices.size()); }
    Eigen::Vector3d ap(const Eigen::VectorXd& x) const { return {x(0), x(1), ap_up_m}; }
    double predict(const Eigen::VectorXd& x, const Row& r) const { return (r.rx - ap(x)).norm() + x(2 + r.k); }
    // Range variance plus the fix covariance on the line of sight.
    double variance(const Eigen::VectorXd& x, const Row& r) const {
        const Eigen::Vector3d u = unit_from(ap(x), r.rx);
        return std::max(r.var_m2 + u.dot(r.rx_cov * u), 1e-6);
    }
    double cost(const Eigen::VectorXd& x, Loss loss) const {
        double sum = 0.0;
        for (const Row& r : rows) sum += rho(loss, (r.r_m - predict(x, r)) / std::sqrt(variance(x, r)), *config);
        const Eigen::VectorXd d = x - prior_mean;
        return sum + 0.5 * d.dot(prior_info * d);
    }
    void normal(const Eigen::VectorXd& x, Loss loss, Eigen::MatrixXd& a, Eigen::VectorXd& g) const {
        a = prior_info;
        g = prior_info * (prior_mean - x);
        for (const Row& r : rows) {
            const double var = variance(x, r);
            const double res = r.r_m - predict(x, r);
            const double w = weight(loss, res / std::sqrt(var), *config) / var;
            const Eigen::RowVectorXd j = ftm_model::jacobian(x, ap_up_m, r.rx, r.k);
            a += w * j.transpose() * j;
            g += w * j.transpose() * res;
        }
    }
};

// How many of the device's references (itself included) share this
// reference's fix error: Σ_j ρ_ij, ρ = exp(−|Δt|/τ). The exact variance
// inflation for a mean of equally correlated samples; an approximation for
// the varying lines of sight of an AP solve.
double correlated_fix_count(const std::vector<FtmReference>& refs, const FtmReference& ref, double tau_s) {
    if (tau_s <= 0.0) return 1.0;
    double n = 0.0;
    for (const auto& other : refs) {
        if (other.device != ref.device) continue;
        const double dt_s = static_cast<double>((other.epoch_utc - ref.epoch_utc).count()) * 1e-9;
        n += std::exp(-std::abs(dt_s) / tau_s);
    }
    return std::max(n, 1.0);
}

Problem build(const std::vector<FtmReference>& refs, const FtmLocatorConfig& config) {
    Problem pb;
    pb.config = &config;
    double up = 0.0;
    for (const auto& ref : refs) {
        up += ref.rx_enu_m.z();
        if (std::find(pb.devices.begin(), pb.devices.end(), ref.device) == pb.devices.end()) {
            pb.devices.push_back(ref.device);
        }
    }
    std::sort(pb.devices.begin(), pb.devices.end());
    pb.ap_up_m = (refs.empty() ? 0.0 : up / static_cast<double>(refs.size())) + config.assumed_up_m;
    for (const auto& ref : refs) {
        const int k = static_cast<int>(std::lower_bound(pb.devices.begin(), pb.devices.end(), ref.device) -
                                       pb.devices.begin());
        const double n = static_cast<double>(ref.ranges.size()) *
                         correlated_fix_count(refs, ref, config.fix_error_correlation_s);
        for (const auto& s : ref.ranges) {
            pb.rows.push_back({ref.rx_enu_m + s.rx_offset_m, ref.rx_cov_enu_m2 * n, s.range_m, s.range_var_m2, k});
        }
    }
    const int m = pb.size();
    pb.prior_info = Eigen::MatrixXd::Zero(m, m);
    pb.prior_mean = Eigen::VectorXd::Zero(m);
    const double s2 = config.bias_prior_sigma_m * config.bias_prior_sigma_m;
    for (int k = 2; k < m; ++k) {
        pb.prior_info(k, k) = 1.0 / s2;
        pb.prior_mean(k) = config.bias_prior_m;
    }
    return pb;
}

// Huber, then Cauchy from its solution (robust_stages).
FtmApSolution solve_from(const Problem& pb, const Eigen::Vector2d& start) {
    Eigen::VectorXd x = pb.prior_mean;
    x.head<2>() = start;
    FtmApSolution out;
    const LmResult lm =
        robust_levenberg_marquardt(pb, Loss::Cauchy, x, {pb.config->max_iterations, pb.config->tolerance_m, 2});
    out.iterations = lm.iterations;
    out.converged = lm.converged;
    const auto cov = solution_covariance(pb, x, Loss::Cauchy);
    if (!x.allFinite() || !cov) return out;
    out.cov_state = *cov;
    out.ap_enu_m = pb.ap(x);
    out.cov_enu_m2.topLeftCorner<2, 2>() = out.cov_state.topLeftCorner<2, 2>();
    out.cov_enu_m2(2, 2) = pb.config->assumed_up_sigma_m * pb.config->assumed_up_sigma_m;
    out.devices = pb.devices;
    out.bias_m = x.tail(pb.size() - 2);
    out.bias_sigma_m = out.cov_state.diagonal().tail(pb.size() - 2).cwiseSqrt();
    double sum2 = 0.0;
    for (const auto& r : pb.rows) {
        const double res = r.r_m - pb.predict(x, r);
        sum2 += res * res;
        if (std::abs(res) > pb.config->outlier_sigma * std::sqrt(pb.variance(x, r))) ++out.outlier_count;
    }
    out.range_count = pb.rows.size();
    out.residual_rms_m = pb.rows.empty() ? 0.0 : std::sqrt(sum2 / static_cast<double>(pb.rows.size()));
    out.cost = pb.cost(x, Loss::Cauchy);
    out.valid = true;
    return out;
}

struct Line : ReferenceLine {
    Eigen::Vector2d perp() const { return {-dir.y(), dir.x()}; }
    Eigen::Vector2d mirror(const Eigen::Vector2d& p) const {
        const Eigen::Vector2d d = p - centre;
        return centre + dir * dir.dot(d) - perp() * perp().dot(d);
    }
    double side(const Eigen::Vector2d& p) const { return perp().dot(p - centre); }
};

Line line_of(const std::vector<FtmReference>& refs) {
    std::vector<Eigen::Vector3d> positions;
    for (const auto& r : refs) positions.push_back(r.rx_enu_m);
    return Line{reference_line(positions)};
}

// The best solution on the other side of the references' line from `best`:
// LM from best's mirror image and from a point 20 m off the line on that side.
FtmApSolution mirror_side(const Problem& pb, const Line& line, const FtmApSolution& best) {
    const Eigen::Vector2d p = best.ap_enu_m.head<2>();
    const double side = line.side(p) >= 0.0 ? 1.0 : -1.0;
    FtmApSolution found;
    for (const Eigen::Vector2d& s0 : {line.mirror(p), Eigen::Vector2d(line.centre - side * 20.0 * line.perp())}) {
        FtmApSolution s = solve_from(pb, s0);
        const bool other = s.valid && line.side(s.ap_enu_m.head<2>()) * side < 0.0 &&
                           (s.ap_enu_m - best.ap_enu_m).head<2>().norm() >= pb.config->mirror_min_separation_m;
        if (other && (!found.valid || s.cost < found.cost)) found = std::move(s);
    }
    return found;
}

}  // namespace

std::optional<std::pair<double, double>> FtmApSolution::bias_of(const std::string& device) const {
    for (std::size_t i = 0; i < devices.size(); ++i) {
        if (devices[i] == device) {
            const auto k = static_cast<Eigen::Index>(i);
            return std::make_pair(bias_m(k), bias_sigma_m(k));
        }
    }
    return std::nullopt;
}

namespace ftm_model {

double range(const Eigen::VectorXd& x, double ap_up_m, const Eigen::Vector3d& rx_m, int k) {
    return (rx_m - Eigen::Vector3d(x(0), x(1), ap_up_m)).norm() + x(2 + k);
}

Eigen::RowVectorXd jacobian(const Eigen::VectorXd& x, double ap_up_m, const Eigen::Vector3d& rx_m, int k) {
    const Eigen::Vector3d u = unit_from(Eigen::Vector3d(x(0), x(1), ap_up_m), rx_m);
    Eigen::RowVectorXd j = Eigen::RowVectorXd::Zero(x.size());
    j(0) = -u(0);
    j(1) = -u(1);
    j(2 + k) = 1.0;
    return j;
}

}  // namespace ftm_model

// Starts: the warm start (or the centroid, nudged off it) and its mirror
// image, plus 20 m either side when on the line; the lowest cost wins. Then
// the best answer on the other side decides whether it is ambiguous.
FtmApSolution solve_ftm_ap(const std::vector<FtmReference>& refs, const FtmLocatorConfig& config,
                           const std::optional<Eigen::Vector2d>& initial_en_m) {
    FtmApSolution best;
    if (refs.size() < std::max<std::size_t>(config.min_references, 3)) return best;
    const Problem pb = build(refs, config);
    const Line line = line_of(refs);
    const Eigen::Vector2d start = initial_en_m.value_or(line.centre + Eigen::Vector2d(1.0, 1.0));
    std::vector<Eigen::Vector2d> starts{start, line.mirror(start)};
    if (std::abs(line.side(start)) < 1.0) {
        starts.emplace_back(line.centre + 20.0 * line.perp());
        starts.emplace_back(line.centre - 20.0 * line.perp());
    }
    for (const auto& s0 : starts) {
        FtmApSolution s = solve_from(pb, s0);
        if (s.valid && (!best.valid || s.cost < best.cost)) best = std::move(s);
    }
    if (!best.valid) return best;
    best.cross_spread_m = line.cross_spread_m;
    best.reference_count = refs.size();
    std::vector<Eigen::Vector3d> pos;
    for (const auto& r : refs) pos.push_back(r.rx_enu_m);
    best.hdop = waploc_hdop(pos, best.ap_enu_m);
    const FtmApSolution other = mirror_side(pb, line, best);
    best.mirror_cost = other.valid ? other.cost : std::numeric_limits<double>::infinity();
    best.ambiguous = other.valid && other.cost - best.cost < config.mirror_min_cost_gap;
    best.located = !best.ambiguous && std::isfinite(best.hdop) && refs.size() >= config.min_located_references;
    return best;
}

// ---- FtmLocator -------------------------------------------------------------

FtmLocator::FtmLocator(FtmLocatorConfig config) : config_(config) {}

bool FtmLocator::add(const FtmObservation& obs) {
    ++counters_.observations;
    const FtmRangeSample sample{obs.t_utc, obs.range_m, obs.range_var_m2, obs.rx_offset_m};
    for (auto& r : refs_) {
        if (r.device == obs.device && r.epoch_utc == obs.reference_utc) {
            r.ranges.push_back(sample);
            if (r.ranges.size() > config_.max_ranges_per_reference) r.ranges.erase(r.ranges.begin());
            dirty_ = true;
            return true;
        }
    }
    for (const auto& r : refs_) {
        if ((r.rx_enu_m - obs.rx_enu_m).head<2>().norm() < config_.min_reference_spacing_m) {
            ++counters_.too_close;
            return false;
        }
    }
    const bool changed = offer({obs.device, obs.reference_utc, obs.rx_enu_m, obs.rx_cov_enu_m2, {sample}});
    dirty_ = dirty_ || changed;
    return changed;
}

bool FtmLocator::offer(FtmReference ref) {
    if (refs_.size() < config_.max_references) {
        refs_.push_back(std::move(ref));
        ++counters_.references_added;
        return true;
    }
    return replace_by_hdop(std::move(ref));
}

// Dynamic replacement (as waploc's ReplaceByHdop, thesis §4.4.2): the swap
// giving the lowest HDOP, only if it is lower than the current HDOP.
bool FtmLocator::replace_by_hdop(FtmReference ref) {
    std::vector<Eigen::Vector3d> pos;
    for (const auto& r : refs_) pos.push_back(r.rx_enu_m);
    const auto best_i = hdop_replacement(std::move(pos), ref.rx_enu_m,
                                         solution_.valid ? std::optional(solution_.ap_enu_m) : std::nullopt);
    if (!best_i) {
        ++counters_.references_declined;
        return false;
    }
    refs_[*best_i] = std::move(ref);
    ++counters_.references_replaced;
    return true;
}

const FtmApSolution& FtmLocator::solve_pending() {
    if (!dirty_) return solution_;
    dirty_ = false;
    ++counters_.solves;
    std::optional<Eigen::Vector2d> warm;
    if (solution_.valid) warm = solution_.ap_enu_m.head<2>();
    FtmApSolution s = solve_ftm_ap(refs_, config_, warm);
    if (!s.valid) {
        ++counters_.failed_solves;
        return solution_;  // keep the last good one
    }
    solution_ = std::move(s);
    return solution_;
}

namespace {

// The Gaussian Fisher information Hᵀ C⁻¹ H of the references at x, with C the
// ranges' own variances plus their fix errors, correlated as one device's GNSS
// errors are: ρ_ij = exp(−|t_i − t_j|/τ), through the Cholesky factors of the
// two fixes' covariances (e_i = L_i·z_i), so C stays positive semi-definite.
// Ranges of one reference share its fix error wholly.
Eigen::MatrixXd correlated_information(const std::vector<FtmReference>& refs, const Problem& pb,
                                       const Eigen::VectorXd& x, double tau_s) {
    struct Row {
        Eigen::RowVectorXd j;
        Eigen::Vector3d fix_part;  // L_iᵀ u_i
        double var_m2;
        const FtmReference* ref;
    };
    std::vector<Row> rows;
    for (const auto& ref : refs) {
        const int k = static_cast<int>(std::lower_bound(pb.devices.begin(), pb.devices.end(), ref.device) -
                                       pb.devices.begin());
        const Eigen::Matrix3d l = covariance_chol(ref.rx_cov_enu_m2);
        for (const auto& sample : ref.ranges) {
            const Eigen::Vector3d rx = ref.rx_enu_m + sample.rx_offset_m;
            const Eigen::Vector3d u = unit_from(pb.ap(x), rx);
            rows.push_back({ftm_model::jacobian(x, pb.ap_up_m, rx, k), l.transpose() * u,
                            std::max(sample.range_var_m2, 1e-6), &ref});
        }
    }
    const auto n = static_cast<Eigen::Index>(rows.size());
    Eigen::MatrixXd c(n, n);
    Eigen::MatrixXd h(n, pb.size());
    for (Eigen::Index i = 0; i < n; ++i) {
        h.row(i) = rows[i].j;
        for (Eigen::Index j = 0; j < n; ++j) {
            const FtmReference& ri = *rows[i].ref;
            const FtmReference& rj = *rows[j].ref;
            double rho = 0.0;
            if (&ri == &rj) {
                rho = 1.0;
            } else if (ri.device == rj.device && tau_s > 0.0) {
                rho = std::exp(-std::abs(static_cast<double>((ri.epoch_utc - rj.epoch_utc).count())) * 1e-9 / tau_s);
            }
            c(i, j) = rho * rows[i].fix_part.dot(rows[j].fix_part);
        }
        c(i, i) += rows[i].var_m2;
    }
    return h.transpose() * c.ldlt().solve(h);
}

}  // namespace

// The bound counts the fix errors as they are correlated (the full C), not
// through the solver's per-reference inflation, which is an approximation.
std::optional<double> FtmLocator::position_bound_m(const Eigen::Vector3d& ap_true_enu_m) const {
    if (refs_.size() < 3) return std::nullopt;
    const Problem pb = build(refs_, config_);
    Eigen::VectorXd x = pb.prior_mean;
    x(0) = ap_true_enu_m.x();
    x(1) = ap_true_enu_m.y();
    const Eigen::MatrixXd a = pb.prior_info + correlated_information(refs_, pb, x, config_.fix_error_correlation_s);
    const auto cov = covariance_from_information(a);
    if (!cov) return std::nullopt;
    return std::sqrt((*cov)(0, 0) + (*cov)(1, 1));
}

}  // namespace seampos::engine
