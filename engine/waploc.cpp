#include "engine/waploc.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "engine/crlb.hpp"
#include "engine/sync.hpp"

namespace seampos::engine {

namespace {

// Unit vector from the AP to the receiver (∂‖rx − ap‖/∂ap = −los); zero when
// they coincide, so the Jacobian stays finite.
Eigen::Vector3d unit_from(const Eigen::Vector3d& ap, const Eigen::Vector3d& rx) {
    const Eigen::Vector3d d = rx - ap;
    const double n = d.norm();
    return n > 1e-9 ? Eigen::Vector3d(d / n) : Eigen::Vector3d::Zero();
}

// IRLS weight ψ(u)/u and loss ρ(u) of a normalised residual u = r/σ.
double robust_weight(RobustLoss loss, double u, const ApLocatorConfig& c) {
    const double a = std::abs(u);
    switch (loss) {
        case RobustLoss::None: return 1.0;
        case RobustLoss::Huber: return a <= c.huber_k ? 1.0 : c.huber_k / a;
        case RobustLoss::Cauchy: return 1.0 / (1.0 + (u / c.cauchy_c) * (u / c.cauchy_c));
    }
    return 1.0;
}

double robust_rho(RobustLoss loss, double u, const ApLocatorConfig& c) {
    const double a = std::abs(u);
    switch (loss) {
        case RobustLoss::None: return 0.5 * u * u;
        case RobustLoss::Huber:
            return a <= c.huber_k ? 0.5 * u * u : c.huber_k * a - 0.5 * c.huber_k * c.huber_k;
        case RobustLoss::Cauchy:
            return 0.5 * c.cauchy_c * c.cauchy_c * std::log1p((u / c.cauchy_c) * (u / c.cauchy_c));
    }
    return 0.5 * u * u;
}

// The AP position of a state of either size, as 3D (2D: the fixed height).
template <int N>
Eigen::Vector3d ap_of(const Eigen::Matrix<double, N, 1>& x, double ap_up_m) {
    if constexpr (N == 4) return {x(0), x(1), ap_up_m};
    else return {x(0), x(1), x(2)};
}

// One window's weighted robust least-squares problem, 2D (N = 4) or 3D (N = 5).
template <int N>
struct Problem {
    using Vec = Eigen::Matrix<double, N, 1>;
    using Mat = Eigen::Matrix<double, N, N>;
    static constexpr int kPos = N - 2;
    struct Row {
        Eigen::Vector3d rx;
        Eigen::Matrix3d rx_cov;  // already scaled by the reference's pseudorange count
        double t_s;
        double p_m;
        double timing_var_m2;
    };
    std::vector<Row> rows;
    double ap_up_m = 0.0;
    Mat prior_info = Mat::Zero();
    Vec prior_mean = Vec::Zero();
    const ApLocatorConfig* config = nullptr;

    double predict(const Vec& x, const Row& r) const {
        return (r.rx - ap_of<N>(x, ap_up_m)).norm() + x(N - 2) + x(N - 1) * r.t_s;
    }
    Eigen::Matrix<double, 1, N> jacobian(const Vec& x, const Row& r) const {
        Eigen::Matrix<double, 1, N> j;
        const Eigen::Vector3d u = unit_from(ap_of<N>(x, ap_up_m), r.rx);
        for (int k = 0; k < kPos; ++k) j(k) = -u(k);
        j(N - 2) = 1.0;
        j(N - 1) = r.t_s;
        return j;
    }
    // Fix covariance on the line of sight plus the timing variance.
    double variance(const Vec& x, const Row& r) const {
        const Eigen::Vector3d u = unit_from(ap_of<N>(x, ap_up_m), r.rx);
        return u.dot(r.rx_cov * u) + r.timing_var_m2;
    }
    double cost(const Vec& x, RobustLoss loss) const {
        double sum = 0.0;
        for (const Row& r : rows) {
            sum += robust_rho(loss, (r.p_m - predict(x, r)) / std::sqrt(variance(x, r)), *config);
        }
        const Vec d = x - prior_mean;
        return sum + 0.5 * d.dot(prior_info * d);
    }
    // Normal equations at x with the IRLS weights of `loss`.
    void normal(const Vec& x, RobustLoss loss, Mat& a, Vec& g) const {
        a = prior_info;
        g = prior_info * (prior_mean - x);
        for (const Row& r : rows) {
            const double var = variance(x, r);
            const double res = r.p_m - predict(x, r);
            const double w = robust_weight(loss, res / std::sqrt(var), *config) / var;
            const Eigen::Matrix<double, 1, N> j = jacobian(x, r);
            a += w * j.transpose() * j;
            g += w * j.transpose() * res;
        }
    }
};

// Levenberg-Marquardt (Marquardt's diagonal scaling) on one loss; returns iterations.
template <int N>
int lm_stage(const Problem<N>& pb, RobustLoss loss, Eigen::Matrix<double, N, 1>& x, bool& converged) {
    using Vec = typename Problem<N>::Vec;
    using Mat = typename Problem<N>::Mat;
    double lambda = 1e-3;
    converged = false;
    int it = 0;
    for (; it < pb.config->max_iterations && !converged; ++it) {
        Mat a;
        Vec g;
        pb.normal(x, loss, a, g);
        const double c0 = pb.cost(x, loss);
        bool accepted = false;
        while (!accepted && lambda < 1e12) {
            Mat damped = a;
            damped.diagonal() += lambda * a.diagonal().cwiseMax(1e-12);
            const Vec step = damped.ldlt().solve(g);
            if (!step.allFinite()) break;
            const Vec xn = x + step;
            if (pb.cost(xn, loss) <= c0) {
                x = xn;
                accepted = true;
                lambda = std::max(lambda / 10.0, 1e-12);
                converged = step.template head<Problem<N>::kPos>().norm() < pb.config->tolerance_m;
            } else {
                lambda *= 10.0;
            }
        }
        if (!accepted) {  // no descent left: at a minimum to machine precision
            converged = true;
        }
    }
    return it;
}

// b0, b1 by linear least squares with the position held at ap (the start of
// LM); with a drift prior b1 is taken from it and only b0 is fitted.
template <int N>
void init_clock(const Problem<N>& pb, const Eigen::Vector3d& ap, Eigen::Matrix<double, N, 1>& x,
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
Problem<N> build_problem(const ApSolveInput& in, const ApLocatorConfig& config, double ap_up_m) {
    Problem<N> pb;
    pb.config = &config;
    pb.ap_up_m = ap_up_m;
    for (const auto& ref : in.references) {
        // The fix error is shared by every pseudorange taken at this position:
        // scaling its covariance by their count makes the position count once.
        const double n = static_cast<double>(ref.pseudoranges.size());
        for (const auto& pr : ref.pseudoranges) {
            pb.rows.push_back({ref.rx_enu_m + pr.rx_offset_m, ref.rx_cov_enu_m2 * n,
                               hal::seconds_of(pr.t_rx_ns - hal::to_ns(in.t0_utc)), pr.p_rel_m,
                               pr.timing_var_m2});
        }
    }
    if (in.prior) {
        const int k = (N == 5 && in.prior->three_d) ? 3 : 2;
        const Eigen::MatrixXd cov = in.prior->cov_m2.topLeftCorner(k, k);
        const Eigen::MatrixXd info = cov.ldlt().solve(Eigen::MatrixXd::Identity(k, k));
        pb.prior_info.topLeftCorner(k, k) = info;
        for (int i = 0; i < k; ++i) pb.prior_mean(i) = in.prior->enu_m(i);
    }
    if (in.drift && in.drift->sigma_mps > 0.0) {
        pb.prior_info(N - 1, N - 1) = 1.0 / (in.drift->sigma_mps * in.drift->sigma_mps);
        pb.prior_mean(N - 1) = in.drift->b1_mps;
    }
    return pb;
}

template <int N>
void fill_solution(const Problem<N>& pb, const Eigen::Matrix<double, N, 1>& x, RobustLoss loss,
                   const ApLocatorConfig& config, ApSolution& out) {
    typename Problem<N>::Mat a;
    typename Problem<N>::Vec g;
    pb.normal(x, loss, a, g);
    const auto ldlt = a.ldlt();
    const auto d = ldlt.vectorD();
    if (ldlt.info() != Eigen::Success || d.minCoeff() <= 1e-12 * std::max(d.maxCoeff(), 1e-300)) {
        out.valid = false;
        return;
    }
    const typename Problem<N>::Mat cov = ldlt.solve(Problem<N>::Mat::Identity());
    out.ap_enu_m = ap_of<N>(x, pb.ap_up_m);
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
        if (std::abs(res) > config.outlier_sigma * std::sqrt(pb.variance(x, r))) ++outliers;
    }
    out.residual_rms_m = pb.rows.empty() ? 0.0 : std::sqrt(sum2 / static_cast<double>(pb.rows.size()));
    out.outlier_count = outliers;
    out.pseudorange_count = pb.rows.size();
    out.three_d = kP == 3;
    out.valid = x.allFinite();
}

template <int N>
ApSolution solve_from(const Problem<N>& pb, const ApSolveInput& in, const ApLocatorConfig& config,
                      double ap_up_m, const Eigen::Vector3d& start) {
    Eigen::Matrix<double, N, 1> x = Eigen::Matrix<double, N, 1>::Zero();
    for (int k = 0; k < Problem<N>::kPos; ++k) x(k) = start(k);
    init_clock<N>(pb, ap_of<N>(x, ap_up_m), x, in.drift);
    ApSolution out;
    bool converged = false;
    // The convex loss first; the redescending Cauchy loss only from its
    // solution, where the outliers already stand out.
    if (config.loss == RobustLoss::None) {
        out.iterations = lm_stage<N>(pb, RobustLoss::None, x, converged);
    } else {
        out.iterations = lm_stage<N>(pb, RobustLoss::Huber, x, converged);
        if (config.loss == RobustLoss::Cauchy) out.iterations += lm_stage<N>(pb, RobustLoss::Cauchy, x, converged);
    }
    out.converged = converged;
    fill_solution<N>(pb, x, config.loss, config, out);
    out.cost = pb.cost(x, config.loss);
    return out;
}

// The references' centroid and main horizontal direction (unit), and their RMS
// spread across it: a straight walk leaves the AP's side of the line ambiguous.
struct Line {
    Eigen::Vector2d centre;
    Eigen::Vector2d dir;
    double cross_spread_m;
};
Line reference_line(const std::vector<ApReference>& refs) {
    Eigen::Vector2d c = Eigen::Vector2d::Zero();
    for (const auto& r : refs) c += r.rx_enu_m.head<2>();
    c /= static_cast<double>(refs.size());
    Eigen::Matrix2d s = Eigen::Matrix2d::Zero();
    for (const auto& r : refs) {
        const Eigen::Vector2d d = r.rx_enu_m.head<2>() - c;
        s += d * d.transpose();
    }
    s /= static_cast<double>(refs.size());
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(s);
    return {c, es.eigenvectors().col(1), std::sqrt(std::max(es.eigenvalues()(0), 0.0))};
}

// LM from several starts, the lowest robust cost wins: the warm start (or the
// prior, or the centroid) and its mirror image across the references' line,
// the other minimum a near-straight walk always has.
template <int N>
ApSolution solve_n(const ApSolveInput& in, const ApLocatorConfig& config, double ap_up_m) {
    const Problem<N> pb = build_problem<N>(in, config, ap_up_m);
    const Line line = reference_line(in.references);
    Eigen::Vector3d start(line.centre.x(), line.centre.y(), ap_up_m);
    start += Eigen::Vector3d(1.0, 1.0, 0.0);  // off the centroid: it may be a reference
    if (in.initial_ap_m) {
        start = *in.initial_ap_m;
    } else if (in.prior) {
        start = in.prior->enu_m;
    }
    std::vector<Eigen::Vector3d> starts{start};
    if (!in.prior) {
        const Eigen::Vector2d d = start.head<2>() - line.centre;
        const Eigen::Vector2d along = line.dir * line.dir.dot(d);
        const Eigen::Vector2d mirrored = line.centre + along - (d - along);
        starts.emplace_back(mirrored.x(), mirrored.y(), start.z());
        if ((d - along).norm() < 1.0) {  // on the line: try both sides explicitly
            const Eigen::Vector2d perp(-line.dir.y(), line.dir.x());
            for (double side : {-1.0, 1.0}) {
                const Eigen::Vector2d p = line.centre + side * 20.0 * perp;
                starts.emplace_back(p.x(), p.y(), start.z());
            }
        }
    }
    ApSolution best;
    for (const auto& s0 : starts) {
        ApSolution s = solve_from<N>(pb, in, config, ap_up_m, s0);
        if (s.valid && (!best.valid || s.cost < best.cost)) best = std::move(s);
    }
    best.cross_spread_m = line.cross_spread_m;
    return best;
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
// drift prior; with a position prior one reference suffices.
bool solvable(const ApSolveInput& in, bool three_d) {
    std::size_t m = 0;
    for (const auto& r : in.references) m += r.pseudoranges.size();
    const std::size_t unknowns = (three_d ? 5 : 4) - (in.drift ? 1 : 0);
    if (in.prior) return !in.references.empty() && m + 2 >= unknowns;
    return in.references.size() >= (three_d ? 4u : 3u) && m >= unknowns;
}

}  // namespace

namespace waploc_model {

double pseudorange(const Eigen::Vector4d& x, double ap_up_m, const Eigen::Vector3d& rx_m, double t_s) {
    return (rx_m - ap_of<4>(x, ap_up_m)).norm() + x(2) + x(3) * t_s;
}

Eigen::RowVector4d jacobian(const Eigen::Vector4d& x, double ap_up_m, const Eigen::Vector3d& rx_m,
                            double t_s) {
    const Eigen::Vector3d u = unit_from(ap_of<4>(x, ap_up_m), rx_m);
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

double waploc_hdop(const std::vector<Eigen::Vector3d>& references_m, const Eigen::Vector3d& ap_m) {
    if (references_m.size() < 3) return crlb::kUnbounded;
    const auto b = crlb::pseudorange_bound(references_m, ap_m,
                                           std::vector<double>(references_m.size(), 1.0), 2);
    return b.bounded ? b.horizontal_rmse_m : crlb::kUnbounded;
}

double ApSolution::offset_rel_ns(hal::UtcTime t) const {
    return (b0_m + b1_mps * hal::seconds_of(hal::to_ns(t) - hal::to_ns(t0_utc))) / kMPerNs;
}

ApSolution solve_ap(const ApSolveInput& in, const ApLocatorConfig& config) {
    const bool three_d = wants_3d(in, config);
    ApSolution out;
    if (in.references.empty() || !solvable(in, three_d)) return out;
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
    std::vector<Eigen::Vector3d> pos;
    for (const auto& r : in.references) pos.push_back(r.rx_enu_m);
    out.hdop = waploc_hdop(pos, out.ap_enu_m);
    return out;
}

// ---- ApLocator ---------------------------------------------------------------

ApLocator::ApLocator(ApLocatorConfig config) : config_(config) {}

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
    if (!solution_.valid || !solution_.converged || hal::to_ns(solution_.t0_utc) != t0_ns_) return false;
    if (prior_) return true;
    return solution_.hdop <= config_.max_prior_hdop &&
           solution_.cross_spread_m >= config_.min_cross_spread_m;
}

void ApLocator::start_new_window() {
    if (window_solution_good()) {
        prior_ = ApPositionPrior{solution_.ap_enu_m, solution_.cov_enu_m2, solution_.three_d};
    }
    refs_.clear();
    window_open_ = false;
}

// A window whose geometry is still poor (a short straight walk) stays open
// longer rather than handing on a prior it cannot support.
void ApLocator::maybe_close_window(std::int64_t t_ns) {
    if (!window_open_ || config_.clock_window_s <= 0.0) return;
    const double age_s = hal::seconds_of(t_ns - t0_ns_);
    if (age_s <= config_.clock_window_s) return;
    if (window_solution_good() || age_s > config_.clock_window_s * config_.max_window_factor) {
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
    const std::int64_t t_ns = hal::to_ns(obs.t_rx_utc);
    maybe_close_window(t_ns);
    if (!window_open_) {
        window_open_ = true;
        t0_ns_ = t_ns;
        anchor_ns_ = t_ns - obs.t_tx_ap_ns;
        ++counters_.windows;
    }
    const double var_ns2 = obs.t_rx_sigma_ns * obs.t_rx_sigma_ns + obs.tx_sigma_ns * obs.tx_sigma_ns;
    const ApPseudorange pr{t_ns, static_cast<double>(t_ns - obs.t_tx_ap_ns - anchor_ns_) * kMPerNs,
                           var_ns2 * kMPerNs * kMPerNs, obs.rx_offset_m};
    const bool changed = place(obs, pr);
    dirty_ = dirty_ || changed;
    return changed;
}

bool ApLocator::place(const ApObservation& obs, const ApPseudorange& pr) {
    for (auto& r : refs_) {
        if (r.device != obs.device) continue;
        // The same fix epoch is the same reference; without epochs, the same place.
        const bool same = (obs.reference_utc_ns && r.epoch_utc_ns)
                              ? *obs.reference_utc_ns == *r.epoch_utc_ns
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
    return offer_reference({obs.device, obs.reference_utc_ns, obs.rx_enu_m, obs.rx_cov_enu_m2, {pr}});
}

// Dynamic replacement (thesis §4.4.2): with the set full, the new position
// takes the place whose swap gives the lowest HDOP, only if that HDOP is
// lower than the current one; so HDOP never increases.
bool ApLocator::offer_reference(ApReference ref) {
    if (keep_first_declines(ref)) {
        ++counters_.references_declined;
        return false;
    }
    if (refs_.size() < config_.max_references) {
        refs_.push_back(std::move(ref));
        ++counters_.references_added;
        return true;
    }
    if (config_.policy == ReferencePolicy::KeepFirst || refs_.empty()) {
        ++counters_.references_declined;
        return false;
    }
    return replace_by_hdop(std::move(ref));
}

// Keep-first keeps its set for good, so the third position must leave the
// line of the first two (else the AP's side of that line is never resolved).
bool ApLocator::keep_first_declines(const ApReference& ref) const {
    if (config_.policy != ReferencePolicy::KeepFirst || refs_.size() != 2) return false;
    const Eigen::Vector2d a = refs_[0].rx_enu_m.head<2>();
    const Eigen::Vector2d d = refs_[1].rx_enu_m.head<2>() - a;
    if (d.norm() <= 0.0) return false;
    const Eigen::Vector2d v = ref.rx_enu_m.head<2>() - a;
    const double cross = std::abs(d.x() * v.y() - d.y() * v.x()) / d.norm();
    return cross < config_.min_cross_spread_m;
}

bool ApLocator::replace_by_hdop(ApReference ref) {
    Eigen::Vector3d ap = Eigen::Vector3d::Zero();
    if (solution_.valid) {
        ap = solution_.ap_enu_m;
    } else {
        for (const auto& r : refs_) ap += r.rx_enu_m;
        ap /= static_cast<double>(refs_.size());
    }
    std::vector<Eigen::Vector3d> pos = reference_positions();
    const double current = waploc_hdop(pos, ap);
    double best = current;
    std::optional<std::size_t> best_i;
    for (std::size_t i = 0; i < pos.size(); ++i) {
        const Eigen::Vector3d keep = pos[i];
        pos[i] = ref.rx_enu_m;
        const double h = waploc_hdop(pos, ap);
        pos[i] = keep;
        if (h < best) {
            best = h;
            best_i = i;
        }
    }
    if (!best_i) {
        ++counters_.references_declined;
        return false;
    }
    refs_[*best_i] = std::move(ref);
    ++counters_.references_replaced;
    return true;
}

ApSolveInput ApLocator::window_input() const {
    ApSolveInput in;
    in.references = refs_;
    in.t0_utc = hal::utc_from_ns(t0_ns_);
    in.anchor_ns = anchor_ns_;
    in.prior = prior_;
    in.drift = drift_prior_;
    return in;
}

void ApLocator::solve() {
    ApSolveInput in = window_input();
    if (solution_.valid) in.initial_ap_m = solution_.ap_enu_m;  // warm start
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
    if (refs_.empty()) return std::nullopt;
    const ApSolveInput in = window_input();
    // The Fisher information at the truth: no robust down-weighting (the
    // bound is for the Gaussian model), the solver's variances and columns.
    const Problem<4> pb = build_problem<4>(in, config_, ap_true_enu_m.z());
    Eigen::Vector4d x(ap_true_enu_m.x(), ap_true_enu_m.y(), solution_.b0_m, solution_.b1_mps);
    Eigen::Matrix4d a;
    Eigen::Vector4d g;
    pb.normal(x, RobustLoss::None, a, g);
    const auto ldlt = a.ldlt();
    const auto d = ldlt.vectorD();
    if (ldlt.info() != Eigen::Success || d.minCoeff() <= 1e-12 * std::max(d.maxCoeff(), 1e-300)) {
        return std::nullopt;
    }
    const Eigen::Matrix4d cov = ldlt.solve(Eigen::Matrix4d::Identity());
    return std::sqrt(cov(0, 0) + cov(1, 1));
}

}  // namespace seampos::engine
