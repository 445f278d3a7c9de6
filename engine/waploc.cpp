#include "engine/waploc.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <string_view>

#include "engine/crlb.hpp"
#include "engine/sync.hpp"

namespace seampos::engine {

namespace {

// The AP position of a state of either size, as 3D (2D: the fixed height).
template <int N>
Eigen::Vector3d ap_of(const Eigen::Matrix<double, N, 1>& x, double ap_up_m) {
    if constexpr (N == 4) return {x(0), x(1), ap_up_m};
    else return {x(0), x(1), x(2)};
}

// One window's weighted robust least-squares problem, 2D (N = 4: e, n, b0, b1)
// or 3D (N = 5), plus one offset o_k per reference: the AP clock's wander off
// the line b0 + b1·t at that reference's epoch plus the reference fix's error
// along the line of sight, which every pseudorange taken there shares. Their
// prior N(0, C) couples the references: C = the clock's two-state process
// noise integrated from the earliest reference (engine/time's process_noise)
// + diag(losᵀ·Σ_fix·los). A linear clock over minutes is wrong for a white-FM
// oscillator (2.3 ns at 1 s is 23 ns, 7 m, at 100 s), and treating it as one
// made far-apart references look exact. After a closed clock window, three
// states z per device follow the offsets: its fix error at the previous
// window's end, which the fixes here partly share (Gauss-Markov over
// fix_error_correlation_s), with the previous posterior as their joint prior.
template <int N>
struct Problem {
    static constexpr int kMaxZ = 3 * static_cast<int>(kMaxCarriedFixErrors);
    static constexpr int kMax = N + static_cast<int>(kMaxApReferences) + kMaxZ;
    using Vec = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMax, 1>;
    using Mat = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMax, kMax>;
    using RefMat = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxApReferences, kMaxApReferences>;
    using CarryMat = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxApReferences, kMaxZ>;
    using LosMat = Eigen::Matrix<double, 3, Eigen::Dynamic, 0, 3, static_cast<int>(kMaxApReferences)>;
    static constexpr int kPos = N - 2;
    struct Row {
        Eigen::Vector3d rx;
        double t_s;
        double p_m;
        double var_m2;       // timing + the clock's wander between the row and its reference epoch
        int ref;
    };
    struct Ref {
        Eigen::Vector3d rx;   // the fix (the line of sight of its error)
        Eigen::Matrix3d rx_cov_chol;  // L of the fix's covariance L·Lᵀ
        int device = 0;       // fixes of one device share a slowly varying error
        std::int64_t epoch_ns = 0;
        int carry = -1;       // its device's carried fix error z (index into `carry`), −1: none
        double carry_rho = 0.0;  // exp(−|t − t_carry|/τ)
    };
    // A device's fix error handed on by the previous window: states z (3 each)
    // after the offsets, e = L·z at its epoch.
    struct Carry {
        int device = 0;
        std::int64_t epoch_ns = 0;
    };
    // The offsets' prior given the carried z: o ~ N(b·z, info⁻¹).
    struct OffsetPrior {
        RefMat info;
        CarryMat b;
    };
    std::vector<Row> rows;
    std::vector<Ref> refs;
    std::vector<Carry> carry;
    std::vector<std::string> device_names;
    RefMat clock_cov;         // offsets' clock part, m²
    RefMat fix_rho;           // exp(−|Δt|/τ) between one device's references, 0 across devices; empty: τ = 0
    // The joint prior of the position and the carried z (a closed window's
    // posterior): state indices, information, mean. Empty: prior_info alone.
    std::vector<int> joint_idx;
    ApPriorMat joint_info;
    ApPriorVec joint_mean;
    double ap_up_m = 0.0;
    Eigen::Matrix<double, N, N> prior_info = Eigen::Matrix<double, N, N>::Zero();
    Eigen::Matrix<double, N, 1> prior_mean = Eigen::Matrix<double, N, 1>::Zero();
    const ApLocatorConfig* config = nullptr;

    Eigen::Index ref_count() const { return static_cast<Eigen::Index>(refs.size()); }
    Eigen::Index z_count() const { return 3 * static_cast<Eigen::Index>(carry.size()); }
    int size() const { return N + static_cast<int>(ref_count() + z_count()); }
    double predict(const Vec& x, const Row& r) const {
        return (r.rx - ap_of(x)).norm() + x(N - 2) + x(N - 1) * r.t_s + x(N + r.ref);
    }
    Eigen::Vector3d ap_of(const Vec& x) const {
        if constexpr (N == 4) return {x(0), x(1), ap_up_m};
        else return {x(0), x(1), x(2)};
    }
    // Each reference's fix error seen along its line of sight: a_k = L_kᵀ·u_k.
    LosMat los(const Vec& x) const {
        const Eigen::Vector3d ap = ap_of(x);
        LosMat a(3, ref_count());
        for (Eigen::Index k = 0; k < ref_count(); ++k) {
            const Ref& r = refs[static_cast<std::size_t>(k)];
            a.col(k) = r.rx_cov_chol.transpose() * unit_from(ap, r.rx);
        }
        return a;
    }
    // The offsets' prior at x (the fix part follows the line of sight).
    // One device's fix errors drift slowly (Corr = exp(−|Δt|/τ), τ =
    // fix_error_correlation_s): with e_k = L_k·z_k and Corr(z_j, z_k) = ρ·I,
    // Cov(u_j·e_j, u_k·e_k) = ρ·(L_jᵀu_j)·(L_kᵀu_k), a Schur product of two PSD
    // matrices. Given a carried z (Gauss-Markov, so Markov): the mean ρ_k·a_kᵀz
    // and the conditional covariance (ρ_jk − ρ_j·ρ_k)·a_jᵀa_k.
    OffsetPrior offset_prior(const Vec& x) const {
        RefMat c = clock_cov;
        const LosMat a = los(x);
        for (Eigen::Index k = 0; k < ref_count(); ++k) {
            const double r = refs[static_cast<std::size_t>(k)].carry_rho;
            c(k, k) += std::max(a.col(k).squaredNorm() * (1.0 - r * r), 1e-6);
        }
        add_fix_error_correlation(a, c, true);
        OffsetPrior out{c.ldlt().solve(RefMat::Identity(c.rows(), c.cols())), CarryMat::Zero(ref_count(), z_count())};
        for (Eigen::Index k = 0; k < ref_count(); ++k) {
            const Ref& r = refs[static_cast<std::size_t>(k)];
            if (r.carry >= 0) out.b.template block<1, 3>(k, 3 * r.carry) = r.carry_rho * a.col(k).transpose();
        }
        return out;
    }
    // Off the diagonal: ρ_jk·a_jᵀa_k, less ρ_j·ρ_k·a_jᵀa_k given a carried z (`conditional`).
    void add_fix_error_correlation(const LosMat& a, RefMat& c, bool conditional) const {
        if (fix_rho.size() == 0) return;
        const auto n = ref_count();
        for (Eigen::Index j = 0; j < n; ++j) {
            for (Eigen::Index k = j + 1; k < n; ++k) {
                if (fix_rho(j, k) == 0.0) continue;
                const Ref& rj = refs[static_cast<std::size_t>(j)];
                const Ref& rk = refs[static_cast<std::size_t>(k)];
                const double given = conditional && rj.carry >= 0 ? rj.carry_rho * rk.carry_rho : 0.0;
                const double v = (fix_rho(j, k) - given) * a.col(j).dot(a.col(k));
                c(j, k) += v;
                c(k, j) += v;
            }
        }
    }
    ApPriorVec joint_x(const Vec& x) const {
        ApPriorVec v(static_cast<Eigen::Index>(joint_idx.size()));
        for (std::size_t i = 0; i < joint_idx.size(); ++i) v(static_cast<Eigen::Index>(i)) = x(joint_idx[i]);
        return v;
    }
    double prior_cost(const Vec& x) const {
        const Eigen::Matrix<double, N, 1> d = x.template head<N>() - prior_mean;
        const OffsetPrior op = offset_prior(x);
        const Vec r = x.segment(N, ref_count()) - op.b * x.tail(z_count());
        double cost = 0.5 * d.dot(prior_info * d) + 0.5 * r.dot(op.info * r);
        if (!joint_idx.empty()) {
            const ApPriorVec dj = joint_x(x) - joint_mean;
            cost += 0.5 * dj.dot(joint_info * dj);
        }
        return cost;
    }
    double cost(const Vec& x, RobustLoss loss) const {
        double sum = 0.0;
        for (const Row& r : rows) sum += robust_rho(loss, (r.p_m - predict(x, r)) / std::sqrt(r.var_m2), config->robust);
        return sum + prior_cost(x);
    }
    // ½·rᵀ·info·r with r = o − b·z: the Jacobians are I (o) and −b (z).
    void add_offset_prior(const Vec& x, Mat& a, Vec& g) const {
        const auto k = ref_count();
        const auto m = z_count();
        const OffsetPrior op = offset_prior(x);
        const Vec r = x.segment(N, k) - op.b * x.tail(m);
        a.block(N, N, k, k) += op.info;
        g.segment(N, k) -= op.info * r;
        if (m == 0) return;
        const CarryMat ib = op.info * op.b;
        a.block(N, N + k, k, m) -= ib;
        a.block(N + k, N, m, k) -= ib.transpose();
        a.block(N + k, N + k, m, m) += op.b.transpose() * ib;
        g.tail(m) += ib.transpose() * r;
    }
    void add_joint_prior(const Vec& x, Mat& a, Vec& g) const {
        if (joint_idx.empty()) return;
        const ApPriorVec gj = joint_info * (joint_mean - joint_x(x));
        for (std::size_t i = 0; i < joint_idx.size(); ++i) {
            const auto ii = static_cast<Eigen::Index>(i);
            g(joint_idx[i]) += gj(ii);
            for (std::size_t j = 0; j < joint_idx.size(); ++j) a(joint_idx[i], joint_idx[j]) += joint_info(ii, static_cast<Eigen::Index>(j));
        }
    }
    // Normal equations at x with the IRLS weights of `loss`.
    void normal(const Vec& x, RobustLoss loss, Mat& a, Vec& g) const {
        const int n = size();
        a = Mat::Zero(n, n);
        g = Vec::Zero(n);
        a.template topLeftCorner<N, N>() = prior_info;
        g.template head<N>() = prior_info * (prior_mean - x.template head<N>());
        add_offset_prior(x, a, g);
        add_joint_prior(x, a, g);
        for (const Row& r : rows) {
            const double res = r.p_m - predict(x, r);
            const double w = robust_weight(loss, res / std::sqrt(r.var_m2), config->robust) / r.var_m2;
            const Eigen::Vector3d u = unit_from(ap_of(x), r.rx);
            Eigen::Matrix<double, 1, N> j;
            for (int c = 0; c < kPos; ++c) j(c) = -u(c);
            j(N - 2) = 1.0;
            j(N - 1) = r.t_s;
            const int o = N + r.ref;
            a.template topLeftCorner<N, N>() += w * j.transpose() * j;
            a.template block<N, 1>(0, o) += w * j.transpose();
            a.template block<1, N>(o, 0) += w * j;
            a(o, o) += w;
            g.template head<N>() += w * j.transpose() * res;
            g(o) += w * res;
        }
    }
};

// Levenberg-Marquardt (Marquardt's diagonal scaling) on one loss; returns iterations.
template <int N>
int lm_stage(const Problem<N>& pb, RobustLoss loss, typename Problem<N>::Vec& x, bool& converged) {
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

// A reference's epoch: its fix's, else the mean time of its pseudoranges.
std::int64_t reference_epoch_ns(const ApReference& ref) {
    if (ref.epoch_utc_ns) return *ref.epoch_utc_ns;
    if (ref.pseudoranges.empty()) return 0;
    const std::int64_t first = ref.pseudoranges.front().t_rx_ns;
    std::int64_t sum = 0;  // offsets from the first: seconds, far from overflow
    for (const auto& pr : ref.pseudoranges) sum += pr.t_rx_ns - first;
    return first + sum / static_cast<std::int64_t>(ref.pseudoranges.size());
}

// The clock part of the offsets' prior: the two-state clock process (white FM
// + random-walk FM) run from the earliest reference epoch, offset-offset terms
// Cov(o_j, o_k) = [F(t_k − t_j)·P_j]₀₀ for t_j ≤ t_k, in m².
template <int N>
typename Problem<N>::RefMat clock_offsets_cov(const std::vector<std::int64_t>& epochs, const ClockNoise& noise) {
    const auto k = static_cast<Eigen::Index>(epochs.size());
    typename Problem<N>::RefMat c = Problem<N>::RefMat::Zero(k, k);
    std::vector<Eigen::Index> order(epochs.size());
    for (Eigen::Index i = 0; i < k; ++i) order[static_cast<std::size_t>(i)] = i;
    std::sort(order.begin(), order.end(), [&](Eigen::Index a, Eigen::Index b) {
        return epochs[static_cast<std::size_t>(a)] < epochs[static_cast<std::size_t>(b)];
    });
    std::vector<Eigen::Matrix2d> p(epochs.size(), Eigen::Matrix2d::Zero());  // [ns², ns·ppb; ppb²]
    const auto t_of = [&](std::size_t i) { return epochs[static_cast<std::size_t>(order[i])]; };
    for (std::size_t i = 1; i < order.size(); ++i) {
        const double dt = hal::seconds_of(t_of(i) - t_of(i - 1));
        const Eigen::Matrix2d f = clock_model::transition_jacobian(dt);
        p[i] = f * p[i - 1] * f.transpose() + clock_model::process_noise(dt, noise);
    }
    for (std::size_t i = 0; i < order.size(); ++i) {
        for (std::size_t j = i; j < order.size(); ++j) {
            const Eigen::Matrix2d f = clock_model::transition_jacobian(hal::seconds_of(t_of(j) - t_of(i)));
            const double v = (f * p[i])(0, 0) * kMPerNs * kMPerNs;
            c(order[i], order[j]) = v;
            c(order[j], order[i]) = v;
        }
    }
    return c;
}

// L with L·Lᵀ = cov; the square root of the diagonal when cov is not positive definite.
Eigen::Matrix3d covariance_chol(const Eigen::Matrix3d& cov) {
    const Eigen::LLT<Eigen::Matrix3d> llt(cov);
    if (llt.info() == Eigen::Success) return llt.matrixL();
    return cov.diagonal().cwiseMax(0.0).cwiseSqrt().asDiagonal();
}

// The fix errors' correlation between references, computed once per problem
// (the prior is evaluated at every LM step).
template <int N>
typename Problem<N>::RefMat fix_error_rho(const std::vector<typename Problem<N>::Ref>& refs, double tau_s) {
    const auto n = static_cast<Eigen::Index>(refs.size());
    typename Problem<N>::RefMat rho = Problem<N>::RefMat::Zero(n, n);
    for (Eigen::Index j = 0; j < n; ++j) {
        for (Eigen::Index k = j + 1; k < n; ++k) {
            const auto& rj = refs[static_cast<std::size_t>(j)];
            const auto& rk = refs[static_cast<std::size_t>(k)];
            if (rj.device != rk.device) continue;
            rho(j, k) = std::exp(-std::abs(hal::seconds_of(rj.epoch_ns - rk.epoch_ns)) / tau_s);
            rho(k, j) = rho(j, k);
        }
    }
    return rho;
}

// A small index per device id (references keep the device as a string).
int device_index(std::vector<std::string_view>& devices, std::string_view id) {
    const auto it = std::find(devices.begin(), devices.end(), id);
    if (it != devices.end()) return static_cast<int>(it - devices.begin());
    devices.push_back(id);
    return static_cast<int>(devices.size()) - 1;
}

// The previous window's fix errors as states z after the offsets, and its
// posterior as one joint prior over [position, z] (docs/waploc.md).
template <int N>
void add_carried_fix_errors(Problem<N>& pb, const ApPositionPrior& prior, std::vector<std::string_view>& devices,
                            double tau_s) {
    for (const auto& fe : prior.fix_errors) {
        if (pb.carry.size() == kMaxCarriedFixErrors) break;
        pb.carry.push_back({device_index(devices, fe.device), fe.epoch_ns});
    }
    for (auto& r : pb.refs) {
        for (std::size_t c = 0; c < pb.carry.size(); ++c) {
            if (pb.carry[c].device != r.device) continue;
            r.carry = static_cast<int>(c);
            r.carry_rho = std::exp(-std::abs(hal::seconds_of(r.epoch_ns - pb.carry[c].epoch_ns)) / tau_s);
        }
    }
    const int k = (N == 5 && prior.three_d) ? 3 : 2;
    std::vector<int> rows;  // rows of the prior's [enu(3), z...]
    for (int i = 0; i < k; ++i) {
        rows.push_back(i);
        pb.joint_idx.push_back(i);
    }
    const int z0 = N + static_cast<int>(pb.refs.size());
    for (int i = 0; i < static_cast<int>(pb.z_count()); ++i) {
        rows.push_back(3 + i);
        pb.joint_idx.push_back(z0 + i);
    }
    const auto n = static_cast<Eigen::Index>(rows.size());
    ApPriorMat cov(n, n);
    pb.joint_mean.resize(n);
    for (Eigen::Index i = 0; i < n; ++i) {
        pb.joint_mean(i) = prior.joint_mean(rows[static_cast<std::size_t>(i)]);
        for (Eigen::Index j = 0; j < n; ++j) cov(i, j) = prior.joint_cov(rows[static_cast<std::size_t>(i)], rows[static_cast<std::size_t>(j)]);
    }
    pb.joint_info = cov.ldlt().solve(ApPriorMat::Identity(n, n));
}

template <int N>
Problem<N> build_problem(const ApSolveInput& in, const ApLocatorConfig& config, double ap_up_m) {
    Problem<N> pb;
    pb.config = &config;
    pb.ap_up_m = ap_up_m;
    std::vector<std::int64_t> epochs;
    // Within a reference's span (its pseudoranges lie around the fix) the clock
    // wanders too: white FM's phase variance grows as h0/2 per second.
    const double wander_m2_per_s = config.clock.h0 / 2.0 * kSpeedOfLightMps * kSpeedOfLightMps;
    std::vector<std::string_view> devices;
    for (const auto& ref : in.references) {
        const std::int64_t epoch = reference_epoch_ns(ref);
        const int k = static_cast<int>(pb.refs.size());
        pb.refs.push_back({ref.rx_enu_m, covariance_chol(ref.rx_cov_enu_m2), device_index(devices, ref.device), epoch});
        epochs.push_back(epoch);
        for (const auto& pr : ref.pseudoranges) {
            const double near_s = std::abs(hal::seconds_of(pr.t_rx_ns - epoch));
            pb.rows.push_back({ref.rx_enu_m + pr.rx_offset_m, hal::seconds_of(pr.t_rx_ns - hal::to_ns(in.t0_utc)),
                               pr.p_rel_m, pr.timing_var_m2 + wander_m2_per_s * near_s, k});
        }
    }
    pb.clock_cov = clock_offsets_cov<N>(epochs, config.clock);
    if (config.fix_error_correlation_s > 0.0) pb.fix_rho = fix_error_rho<N>(pb.refs, config.fix_error_correlation_s);
    const bool carried = in.prior && !in.prior->fix_errors.empty() && config.fix_error_correlation_s > 0.0;
    if (carried) add_carried_fix_errors(pb, *in.prior, devices, config.fix_error_correlation_s);
    for (const auto d : devices) pb.device_names.emplace_back(d);
    if (in.prior && !carried) {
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
void fill_solution(const Problem<N>& pb, const typename Problem<N>::Vec& x, RobustLoss loss,
                   const ApLocatorConfig& config, ApSolution& out) {
    using Mat = typename Problem<N>::Mat;
    Mat a;
    typename Problem<N>::Vec g;
    pb.normal(x, loss, a, g);
    const auto ldlt = a.ldlt();
    const auto d = ldlt.vectorD();
    if (ldlt.info() != Eigen::Success || d.minCoeff() <= 1e-12 * std::max(d.maxCoeff(), 1e-300)) {
        out.valid = false;
        return;
    }
    const Mat cov = ldlt.solve(Mat::Identity(a.rows(), a.cols()));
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
    x_out = x;
    return out;
}

// Each device's last reference epoch in the window, the latest devices first.
template <int N>
std::vector<std::pair<int, std::int64_t>> device_ends(const Problem<N>& pb) {
    std::vector<std::pair<int, std::int64_t>> ends;
    for (const auto& r : pb.refs) {
        const auto it = std::find_if(ends.begin(), ends.end(), [&](const auto& e) { return e.first == r.device; });
        if (it == ends.end()) ends.emplace_back(r.device, r.epoch_ns);
        else it->second = std::max(it->second, r.epoch_ns);
    }
    std::stable_sort(ends.begin(), ends.end(), [](const auto& a, const auto& b) { return a.second > b.second; });
    if (ends.size() > kMaxCarriedFixErrors) ends.resize(kMaxCarriedFixErrors);
    return ends;
}

// Cov(s) before any data, s = (offsets, carried z), and G = Cov(z_end, s) for
// the fix errors z_end at each device's last epoch here.
template <int N>
void carry_covariances(const Problem<N>& pb, const typename Problem<N>::LosMat& a,
                       const std::vector<std::pair<int, std::int64_t>>& ends, double tau_s,
                       typename Problem<N>::Mat& cs, typename Problem<N>::Mat& g) {
    const auto k = pb.ref_count();
    const auto m = pb.z_count();
    const auto rho = [&](std::int64_t t1, std::int64_t t2) { return std::exp(-std::abs(hal::seconds_of(t1 - t2)) / tau_s); };
    typename Problem<N>::RefMat c = pb.clock_cov;
    for (Eigen::Index j = 0; j < k; ++j) c(j, j) += std::max(a.col(j).squaredNorm(), 1e-6);
    pb.add_fix_error_correlation(a, c, false);
    cs = Problem<N>::Mat::Zero(k + m, k + m);
    cs.topLeftCorner(k, k) = c;
    cs.bottomRightCorner(m, m).setIdentity();
    g = Problem<N>::Mat::Zero(3 * static_cast<Eigen::Index>(ends.size()), k + m);
    for (Eigen::Index j = 0; j < k; ++j) {
        const auto& r = pb.refs[static_cast<std::size_t>(j)];
        if (r.carry >= 0) {
            cs.block(j, k + 3 * r.carry, 1, 3) = r.carry_rho * a.col(j).transpose();
            cs.block(k + 3 * r.carry, j, 3, 1) = r.carry_rho * a.col(j);
        }
        for (std::size_t e = 0; e < ends.size(); ++e) {
            if (ends[e].first == r.device) g.block(3 * static_cast<Eigen::Index>(e), j, 3, 1) = rho(ends[e].second, r.epoch_ns) * a.col(j);
        }
    }
    for (std::size_t e = 0; e < ends.size(); ++e) {
        for (std::size_t c2 = 0; c2 < pb.carry.size(); ++c2) {
            if (pb.carry[c2].device != ends[e].first) continue;
            g.block(3 * static_cast<Eigen::Index>(e), k + 3 * static_cast<Eigen::Index>(c2), 3, 3) =
                rho(ends[e].second, pb.carry[c2].epoch_ns) * Eigen::Matrix3d::Identity();
        }
    }
}

// What a closing clock window hands on: its position jointly with each
// device's fix error at the device's last epoch here. Nothing measures those
// z_end directly, and the errors are Gauss-Markov (so Markov): z_end = A·s + η
// with A = Cov(z_end, s)·Cov(s)⁻¹ from the model before data and η independent
// of everything else, so their posterior follows from s's (docs/waploc.md).
template <int N>
ApPositionPrior next_window_prior(const Problem<N>& pb, const typename Problem<N>::Vec& x,
                                  const typename Problem<N>::Mat& cov, const ApSolution& sol, double tau_s) {
    using Mat = typename Problem<N>::Mat;
    const auto ends = device_ends(pb);
    const auto s_n = pb.ref_count() + pb.z_count();
    const auto zn = 3 * static_cast<Eigen::Index>(ends.size());
    Mat cs, g;
    carry_covariances(pb, pb.los(x), ends, tau_s, cs, g);
    const Mat at = cs.ldlt().solve(g.transpose());  // Aᵀ
    constexpr int kP = Problem<N>::kPos;
    ApPositionPrior out{sol.ap_enu_m, sol.cov_enu_m2, sol.three_d, {}, {}, {}};
    for (const auto& [device, epoch] : ends) out.fix_errors.push_back({pb.device_names[static_cast<std::size_t>(device)], epoch});
    out.joint_mean.resize(3 + zn);
    out.joint_mean.head<3>() = sol.ap_enu_m;
    out.joint_mean.tail(zn) = at.transpose() * x.segment(N, s_n);
    out.joint_cov = ApPriorMat::Zero(3 + zn, 3 + zn);
    out.joint_cov.topLeftCorner<3, 3>() = sol.cov_enu_m2;
    const Mat cross = cov.block(0, N, kP, s_n) * at;
    out.joint_cov.block(0, 3, kP, zn) = cross;
    out.joint_cov.block(3, 0, zn, kP) = cross.transpose();
    const Mat zz = at.transpose() * cov.block(N, N, s_n, s_n) * at + Mat::Identity(zn, zn) - g * at;
    out.joint_cov.bottomRightCorner(zn, zn) = 0.5 * (zz + zz.transpose());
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
    typename Problem<N>::Mat a;
    typename Problem<N>::Vec g;
    pb.normal(x, config.loss, a, g);
    const auto ldlt = a.ldlt();
    if (ldlt.info() != Eigen::Success) return;
    const typename Problem<N>::Mat cov = ldlt.solve(Problem<N>::Mat::Identity(a.rows(), a.cols()));
    out.next_window_prior = next_window_prior(pb, x, cov, out, config.fix_error_correlation_s);
}

// LM from every start; the lowest robust cost wins.
template <int N>
ApSolution solve_n(const ApSolveInput& in, const ApLocatorConfig& config, double ap_up_m) {
    const Problem<N> pb = build_problem<N>(in, config, ap_up_m);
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
    if (config.clock_window_s > 0.0 && config.fix_error_correlation_s > 0.0) hand_on(pb, best_x, config, out);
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
    std::vector<Eigen::Vector3d> pos;
    for (const auto& r : in.references) pos.push_back(r.rx_enu_m);
    out.hdop = waploc_hdop(pos, out.ap_enu_m);
    return out;
}

// ---- ApLocator ---------------------------------------------------------------

// A rival minimum this much costlier (χ² 50) is not coming back on a few more pseudoranges.
constexpr double kDecisiveCostGap = 25.0;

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
    if (!solution_.valid || !solution_.converged || hal::to_ns(solution_.t0_utc) != t0_ns_) return false;
    if (prior_) return true;
    return solution_.hdop <= config_.max_prior_hdop && solution_.rival_cost_gap >= config_.min_prior_rival_gap &&
           solution_.cross_spread_m >= config_.min_cross_spread_m;
}

void ApLocator::start_new_window() {
    if (window_solution_good()) {
        prior_ = solution_.next_window_prior ? *solution_.next_window_prior
                                              : ApPositionPrior{solution_.ap_enu_m, solution_.cov_enu_m2, solution_.three_d, {}, {}, {}};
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
    in.t0_utc = hal::utc_from_ns(t0_ns_);
    in.anchor_ns = anchor_ns_;
    in.prior = prior_;
    in.drift = drift_prior_;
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
    const Problem<4> pb = build_problem<4>(in, config_, ap_true_enu_m.z());
    Problem<4>::Vec x = Problem<4>::Vec::Zero(pb.size());
    x.head<4>() << ap_true_enu_m.x(), ap_true_enu_m.y(), solution_.b0_m, solution_.b1_mps;
    Problem<4>::Mat a;
    Problem<4>::Vec g;
    pb.normal(x, RobustLoss::None, a, g);
    const auto ldlt = a.ldlt();
    const auto d = ldlt.vectorD();
    if (ldlt.info() != Eigen::Success || d.minCoeff() <= 1e-12 * std::max(d.maxCoeff(), 1e-300)) {
        return std::nullopt;
    }
    const Problem<4>::Mat cov = ldlt.solve(Problem<4>::Mat::Identity(a.rows(), a.cols()));
    return std::sqrt(cov(0, 0) + cov(1, 1));
}

}  // namespace seampos::engine
