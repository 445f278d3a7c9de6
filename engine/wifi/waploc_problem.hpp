// engine/waploc's internal problem: one clock window's weighted robust
// least-squares problem (Problem<N>), built from an ApSolveInput, and what a
// closing window hands on to the next. Internal to engine/waploc*.cpp; the
// solver (LM, starts, rivals) is in waploc.cpp. See docs/waploc.md.
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include "engine/wifi/locate_common.hpp"
#include "engine/wifi/waploc_solve.hpp"
#include "hal/time.hpp"

namespace seampos::engine::waploc_detail {

// The AP position of a state of either size, as 3D (2D, N = 4: the fixed height).
template <int N, typename State>
Eigen::Vector3d ap_position(const State& x, double ap_up_m) {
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
        hal::UtcTime epoch;
        int carry = -1;       // its device's carried fix error z (index into `carry`), −1: none
        double carry_rho = 0.0;  // exp(−|t − t_carry|/τ)
    };
    // A device's fix error handed on by the previous window: states z (3 each)
    // after the offsets, e = L·z at its epoch.
    struct Carry {
        int device = 0;
        hal::UtcTime epoch;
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
    hal::UtcTime t0_utc;          // the window's start and anchor (the clock's coordinates)
    std::int64_t anchor_ns = 0;
    bool held_clock = false;      // a servo-held clock's line is known: nothing to carry
    bool clock_carried = false;   // the joint prior holds a carried clock (b0, b1)
    Eigen::Matrix<double, N, N> prior_info = Eigen::Matrix<double, N, N>::Zero();
    Eigen::Matrix<double, N, 1> prior_mean = Eigen::Matrix<double, N, 1>::Zero();
    const ApLocatorConfig* config = nullptr;

    Eigen::Index ref_count() const { return static_cast<Eigen::Index>(refs.size()); }
    Eigen::Index z_count() const { return 3 * static_cast<Eigen::Index>(carry.size()); }
    int size() const { return N + static_cast<int>(ref_count() + z_count()); }
    double predict(const Vec& x, const Row& r) const {
        return (r.rx - ap_of(x)).norm() + x(N - 2) + x(N - 1) * r.t_s + x(N + r.ref);
    }
    Eigen::Vector3d ap_of(const Vec& x) const { return ap_position<N>(x, ap_up_m); }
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
        OffsetPrior out{information_from_covariance(c), CarryMat::Zero(ref_count(), z_count())};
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

// A carried clock (ApPositionPrior::clock) at a window starting at t0_utc with
// anchor_ns: [b0, b1] ↦ f·[b0, b1] + [shift_m, 0], plus q_m2, the clock's
// two-state process noise over the gap (m², m²/s, m²/s²).
struct ClockCarry {
    Eigen::Matrix2d f = Eigen::Matrix2d::Identity();
    double shift_m = 0.0;
    Eigen::Matrix2d q_m2 = Eigen::Matrix2d::Zero();
};
ClockCarry clock_carry(const ApCarriedClock& clock, hal::UtcTime t0_utc, std::int64_t anchor_ns,
                       const ClockNoise& noise);

// The carried clock's b0 at that window's start: mean (m) and variance (m²);
// none without a usable carried clock.
struct CarriedOffset {
    double b0_m = 0.0;
    double var_m2 = 0.0;
};
std::optional<CarriedOffset> carried_offset(const ApPositionPrior& prior, hal::UtcTime t0_utc, std::int64_t anchor_ns,
                                            const ClockNoise& noise);

template <int N>
Problem<N> build_problem(const ApSolveInput& in, const ApLocatorConfig& config, double ap_up_m);

// What a closing clock window hands on: its position jointly with each
// device's fix error at its last epoch (x, cov: the winner's state and covariance).
template <int N>
ApPositionPrior next_window_prior(const Problem<N>& pb, const typename Problem<N>::Vec& x,
                                  const typename Problem<N>::Mat& cov, const ApSolution& sol, double tau_s);

}  // namespace seampos::engine::waploc_detail
