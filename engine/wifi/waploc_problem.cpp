// engine/waploc's problem building and the clock-window hand-on (see
// waploc_problem.hpp and docs/waploc.md).
#include "engine/wifi/waploc_problem.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <string_view>

#include "engine/wifi/sync.hpp"

namespace seampos::engine::waploc_detail {

namespace {

// A servo-held clock's line b0 + b1·t is UTC itself: known to these σ (m,
// m/s), not exactly, so the normal equations stay well conditioned.
constexpr double kKnownClockSigmaM = 0.01;
constexpr double kKnownClockRateSigmaMps = 1e-3;

// A reference's epoch: its fix's, else the mean time of its pseudoranges.
hal::UtcTime reference_epoch(const ApReference& ref) {
    if (ref.epoch_utc) return *ref.epoch_utc;
    if (ref.pseudoranges.empty()) return hal::UtcTime{};
    const hal::UtcTime first = ref.pseudoranges.front().t_rx_utc;
    std::int64_t sum = 0;  // offsets from the first: seconds, far from overflow
    for (const auto& pr : ref.pseudoranges) sum += (pr.t_rx_utc - first).count();
    return first + hal::Duration{sum / static_cast<std::int64_t>(ref.pseudoranges.size())};
}

// The clock part of the offsets' prior: the two-state clock process (white FM
// + random-walk FM) run from the earliest reference epoch, offset-offset terms
// Cov(o_j, o_k) = [F(t_k − t_j)·P_j]₀₀ for t_j ≤ t_k, in m².
template <int N>
typename Problem<N>::RefMat clock_offsets_cov(const std::vector<hal::UtcTime>& epochs, const ClockNoise& noise) {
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

// A servo-held clock (ApOffsetPrior::correlation_s > 0): its departure from
// UTC is Gauss-Markov, Cov(o_j, o_k) = σ²·exp(−|t_j − t_k|/τ), in m².
template <int N>
typename Problem<N>::RefMat held_clock_offsets_cov(const std::vector<hal::UtcTime>& epochs, double sigma_m,
                                                   double tau_s) {
    const auto k = static_cast<Eigen::Index>(epochs.size());
    typename Problem<N>::RefMat c(k, k);
    for (Eigen::Index i = 0; i < k; ++i) {
        for (Eigen::Index j = 0; j < k; ++j) {
            const double dt = std::abs(hal::seconds_of(epochs[static_cast<std::size_t>(i)] - epochs[static_cast<std::size_t>(j)]));
            c(i, j) = sigma_m * sigma_m * std::exp(-dt / tau_s);
        }
    }
    return c;
}

// A re-copied clock's departures from its reference, shared between the
// references by how likely they lie in one copy interval (ApOffsetPrior).
template <int N>
void add_copy_departures(typename Problem<N>::RefMat& c, const std::vector<hal::UtcTime>& epochs,
                         const ApOffsetPrior& prior, const ClockNoise& clock) {
    const auto k = static_cast<Eigen::Index>(epochs.size());
    for (Eigen::Index i = 0; i < k; ++i) {
        for (Eigen::Index j = 0; j < k; ++j) {
            const double dt_s = hal::seconds_of(epochs[static_cast<std::size_t>(i)] - epochs[static_cast<std::size_t>(j)]);
            c(i, j) += copy_departure_cov_ns2(prior, clock, dt_s) * kMPerNs * kMPerNs;
        }
    }
}

// The clock's change between a pseudorange and its reference's epoch, near_s
// apart (variance, m²): white FM's random walk, or a held clock's
// Gauss-Markov increment 2σ²(1 − exp(−near/τ)).
double row_wander_m2(const ApSolveInput& in, const ApLocatorConfig& config, double near_s) {
    if (held_clock(in.offset)) {
        const double sigma_m = in.offset->sigma_ns * kMPerNs;
        return 2.0 * sigma_m * sigma_m * -std::expm1(-near_s / in.offset->correlation_s);
    }
    return config.clock.h0 / 2.0 * kSpeedOfLightMps * kSpeedOfLightMps * near_s;
}

// b0 = c·(UTC − AP clock − anchor) at t0 (the window's coordinates). A held
// clock's line is UTC itself (its error is in the offsets): b0 and b1 known;
// each of its settings is a fresh draw, so every window takes the prior anew.
template <int N>
void add_offset_prior(Problem<N>& pb, const ApSolveInput& in) {
    if (!has_offset_prior(in.offset)) return;
    const bool held = held_clock(in.offset);
    // A second set-once prior would count the one setting again in every window.
    if (!held && !takes_set_once_offset_prior(in)) return;
    const double sigma_m = held ? kKnownClockSigmaM : in.offset->sigma_ns * kMPerNs;
    pb.prior_info(N - 2, N - 2) = 1.0 / (sigma_m * sigma_m);
    pb.prior_mean(N - 2) = (in.offset->utc_minus_ap_ns - static_cast<double>(in.anchor_ns)) * kMPerNs;
    if (held) {
        pb.prior_info(N - 1, N - 1) = 1.0 / (kKnownClockRateSigmaMps * kKnownClockRateSigmaMps);
        pb.prior_mean(N - 1) = 0.0;
    }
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
            rho(j, k) = std::exp(-std::abs(hal::seconds_of(rj.epoch - rk.epoch)) / tau_s);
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

// The previous window's fix errors as states z after the offsets.
template <int N>
void add_carried_fix_errors(Problem<N>& pb, const ApPositionPrior& prior, std::vector<std::string_view>& devices,
                            double tau_s) {
    for (const auto& fe : prior.fix_errors) {
        if (pb.carry.size() == kMaxCarriedFixErrors) break;
        pb.carry.push_back({device_index(devices, fe.device), fe.epoch});
    }
    for (auto& r : pb.refs) {
        for (std::size_t c = 0; c < pb.carry.size(); ++c) {
            if (pb.carry[c].device != r.device) continue;
            r.carry = static_cast<int>(c);
            r.carry_rho = std::exp(-std::abs(hal::seconds_of(r.epoch - pb.carry[c].epoch)) / tau_s);
        }
    }
}

// The previous window's posterior as one joint prior over [position, (b0,
// b1), z] (docs/waploc.md), its clock carried to this window's start.
template <int N>
void add_joint_prior(Problem<N>& pb, const ApPositionPrior& prior, const ClockNoise& noise) {
    const int k = (N == 5 && prior.three_d) ? 3 : 2;
    std::vector<int> rows;  // rows of the prior's [enu(3), (b0, b1), z...]
    for (int i = 0; i < k; ++i) {
        rows.push_back(i);
        pb.joint_idx.push_back(i);
    }
    if (pb.clock_carried) {
        for (int i = 0; i < 2; ++i) {
            rows.push_back(3 + i);
            pb.joint_idx.push_back(N - 2 + i);
        }
    }
    const int z_row0 = prior.clock ? 5 : 3;
    const int z0 = N + static_cast<int>(pb.refs.size());
    for (int i = 0; i < static_cast<int>(pb.z_count()); ++i) {
        rows.push_back(z_row0 + i);
        pb.joint_idx.push_back(z0 + i);
    }
    const auto n = static_cast<Eigen::Index>(rows.size());
    ApPriorMat cov(n, n);
    pb.joint_mean.resize(n);
    for (Eigen::Index i = 0; i < n; ++i) {
        pb.joint_mean(i) = prior.joint_mean(rows[static_cast<std::size_t>(i)]);
        for (Eigen::Index j = 0; j < n; ++j) cov(i, j) = prior.joint_cov(rows[static_cast<std::size_t>(i)], rows[static_cast<std::size_t>(j)]);
    }
    if (pb.clock_carried) {
        const ClockCarry step = clock_carry(*prior.clock, pb.t0_utc, pb.anchor_ns, noise);
        ApPriorMat t = ApPriorMat::Identity(n, n);
        t.block<2, 2>(k, k) = step.f;
        pb.joint_mean = t * pb.joint_mean;
        pb.joint_mean(k) += step.shift_m;
        cov = t * cov * t.transpose();
        cov.block<2, 2>(k, k) += step.q_m2;
    }
    pb.joint_info = information_from_covariance(cov);
}

// Each device's last reference epoch in the window, the latest devices first.
template <int N>
std::vector<std::pair<int, hal::UtcTime>> device_ends(const Problem<N>& pb) {
    std::vector<std::pair<int, hal::UtcTime>> ends;
    for (const auto& r : pb.refs) {
        const auto it = std::find_if(ends.begin(), ends.end(), [&](const auto& e) { return e.first == r.device; });
        if (it == ends.end()) ends.emplace_back(r.device, r.epoch);
        else it->second = std::max(it->second, r.epoch);
    }
    std::stable_sort(ends.begin(), ends.end(), [](const auto& a, const auto& b) { return a.second > b.second; });
    if (ends.size() > kMaxCarriedFixErrors) ends.resize(kMaxCarriedFixErrors);
    return ends;
}

// Cov(s) before any data, s = (offsets, carried z), and G = Cov(z_end, s) for
// the fix errors z_end at each device's last epoch here.
template <int N>
void carry_covariances(const Problem<N>& pb, const typename Problem<N>::LosMat& a,
                       const std::vector<std::pair<int, hal::UtcTime>>& ends, double tau_s,
                       typename Problem<N>::Mat& cs, typename Problem<N>::Mat& g) {
    const auto k = pb.ref_count();
    const auto m = pb.z_count();
    const auto rho = [&](hal::UtcTime t1, hal::UtcTime t2) {
        return std::exp(-std::abs(hal::seconds_of(t1 - t2)) / tau_s);
    };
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
            if (ends[e].first != r.device) continue;
            g.block(3 * static_cast<Eigen::Index>(e), j, 3, 1) = rho(ends[e].second, r.epoch) * a.col(j);
        }
    }
    for (std::size_t e = 0; e < ends.size(); ++e) {
        for (std::size_t c2 = 0; c2 < pb.carry.size(); ++c2) {
            if (pb.carry[c2].device != ends[e].first) continue;
            g.block(3 * static_cast<Eigen::Index>(e), k + 3 * static_cast<Eigen::Index>(c2), 3, 3) =
                rho(ends[e].second, pb.carry[c2].epoch) * Eigen::Matrix3d::Identity();
        }
    }
}

}  // namespace

ClockCarry clock_carry(const ApCarriedClock& clock, hal::UtcTime t0_utc, std::int64_t anchor_ns,
                       const ClockNoise& noise) {
    const double dt_s = hal::seconds_of(t0_utc - clock.epoch);
    ClockCarry out;
    out.f = clock_model::transition_jacobian(dt_s);
    out.shift_m = static_cast<double>(clock.anchor_ns - anchor_ns) * kMPerNs;
    out.q_m2 = clock_model::process_noise(std::abs(dt_s), noise) * (kMPerNs * kMPerNs);
    return out;
}

std::optional<CarriedOffset> carried_offset(const ApPositionPrior& prior, hal::UtcTime t0_utc, std::int64_t anchor_ns,
                                            const ClockNoise& noise) {
    if (!prior.clock || !prior.clock->usable || prior.joint_mean.size() < 5) return std::nullopt;
    const ClockCarry step = clock_carry(*prior.clock, t0_utc, anchor_ns, noise);
    const Eigen::Vector2d mean = prior.joint_mean.segment<2>(3);
    const Eigen::Matrix2d cov = prior.joint_cov.block<2, 2>(3, 3);
    const Eigen::Matrix2d carried = step.f * cov * step.f.transpose() + step.q_m2;
    return CarriedOffset{step.f.row(0).dot(mean) + step.shift_m, carried(0, 0)};
}

template <int N>
Problem<N> build_problem(const ApSolveInput& in, const ApLocatorConfig& config, double ap_up_m) {
    Problem<N> pb;
    pb.config = &config;
    pb.ap_up_m = ap_up_m;
    std::vector<hal::UtcTime> epochs;
    // Within a reference's span (its pseudoranges lie around the fix) the clock
    // wanders too (row_wander_m2).
    std::vector<std::string_view> devices;
    for (const auto& ref : in.references) {
        const hal::UtcTime epoch = reference_epoch(ref);
        const int k = static_cast<int>(pb.refs.size());
        pb.refs.push_back({ref.rx_enu_m, covariance_chol(ref.rx_cov_enu_m2), device_index(devices, ref.device), epoch});
        epochs.push_back(epoch);
        for (const auto& pr : ref.pseudoranges) {
            const double near_s = std::abs(hal::seconds_of(pr.t_rx_utc - epoch));
            pb.rows.push_back({ref.rx_enu_m + pr.rx_offset_m, hal::seconds_of(pr.t_rx_utc - in.t0_utc),
                               pr.p_rel_m, pr.timing_var_m2 + row_wander_m2(in, config, near_s), k});
        }
    }
    pb.clock_cov = held_clock(in.offset) ? held_clock_offsets_cov<N>(epochs, in.offset->sigma_ns * kMPerNs, in.offset->correlation_s)
                        : clock_offsets_cov<N>(epochs, config.clock);
    if (has_offset_prior(in.offset) && !held_clock(in.offset) && in.offset->copy_interval_s > 0.0) {
        add_copy_departures<N>(pb.clock_cov, epochs, *in.offset, config.clock);
    }
    if (config.fix_error_correlation_s > 0.0) pb.fix_rho = fix_error_rho<N>(pb.refs, config.fix_error_correlation_s);
    pb.t0_utc = in.t0_utc;
    pb.anchor_ns = in.anchor_ns;
    pb.held_clock = held_clock(in.offset);
    const bool carried_z = in.prior && !in.prior->fix_errors.empty() && config.fix_error_correlation_s > 0.0;
    pb.clock_carried = in.prior && in.prior->clock && in.prior->clock->usable && config.carry_clock && !pb.held_clock;
    if (carried_z) add_carried_fix_errors(pb, *in.prior, devices, config.fix_error_correlation_s);
    if (carried_z || pb.clock_carried) add_joint_prior(pb, *in.prior, config.clock);
    for (const auto d : devices) pb.device_names.emplace_back(d);
    if (in.prior && !carried_z && !pb.clock_carried) {
        const int k = (N == 5 && in.prior->three_d) ? 3 : 2;
        const Eigen::MatrixXd cov = in.prior->cov_m2.topLeftCorner(k, k);
        const Eigen::MatrixXd info = information_from_covariance(cov);
        pb.prior_info.topLeftCorner(k, k) = info;
        for (int i = 0; i < k; ++i) pb.prior_mean(i) = in.prior->enu_m(i);
    }
    // A carried rate holds the drift prior already (the first window took it).
    if (in.drift && in.drift->sigma_mps > 0.0 && !pb.clock_carried) {
        pb.prior_info(N - 1, N - 1) = 1.0 / (in.drift->sigma_mps * in.drift->sigma_mps);
        pb.prior_mean(N - 1) = in.drift->b1_mps;
    }
    add_offset_prior(pb, in);
    return pb;
}

// The earliest reference epoch, where the offsets' clock part starts at 0:
// there the clock is the line b0 + b1·t alone.
template <int N>
hal::UtcTime earliest_epoch(const Problem<N>& pb) {
    hal::UtcTime t = pb.refs.front().epoch;
    for (const auto& r : pb.refs) t = std::min(t, r.epoch);
    return t;
}

// What a closing clock window hands on: its position jointly with its clock
// (b0 + b1·t at its earliest reference epoch, and b1; the wander after that
// epoch is left to the carry's process noise, which over-counts it a little)
// and each device's fix error at the device's last epoch here. Nothing
// measures those z_end directly, and the errors are Gauss-Markov (so Markov):
// z_end = A·s + η with A = Cov(z_end, s)·Cov(s)⁻¹ from the model before data
// and η independent of everything else, so their posterior follows from s's.
// All of it is y = L·x (+ η): Cov(y) = L·cov·Lᵀ (docs/waploc.md).
template <int N>
ApPositionPrior next_window_prior(const Problem<N>& pb, const typename Problem<N>::Vec& x,
                                  const typename Problem<N>::Mat& cov, const ApSolution& sol, double tau_s) {
    using Mat = typename Problem<N>::Mat;
    constexpr int kP = Problem<N>::kPos;
    const bool clock = pb.config->carry_clock && !pb.held_clock && !pb.refs.empty();
    const auto ends = tau_s > 0.0 ? device_ends(pb) : std::vector<std::pair<int, hal::UtcTime>>{};
    const auto s_n = pb.ref_count() + pb.z_count();
    const auto zn = 3 * static_cast<Eigen::Index>(ends.size());
    const Eigen::Index cn = clock ? 2 : 0;
    Mat at = Mat::Zero(s_n, zn);  // Aᵀ
    Mat eta = Mat::Zero(zn, zn);
    if (zn > 0) {
        Mat cs, g;
        carry_covariances(pb, pb.los(x), ends, tau_s, cs, g);
        at = cs.ldlt().solve(g.transpose());
        eta = Mat::Identity(zn, zn) - g * at;
    }
    const hal::UtcTime epoch = clock ? earliest_epoch(pb) : hal::UtcTime{};
    Mat l = Mat::Zero(kP + cn + zn, pb.size());
    for (int i = 0; i < kP; ++i) l(i, i) = 1.0;
    if (clock) {
        l(kP, N - 2) = 1.0;
        l(kP, N - 1) = hal::seconds_of(epoch - pb.t0_utc);
        l(kP + 1, N - 1) = 1.0;
    }
    l.block(kP + cn, N, zn, s_n) = at.transpose();
    const typename Problem<N>::Vec y = l * x;
    Mat cy = l * cov * l.transpose();
    cy.bottomRightCorner(zn, zn) += eta;
    ApPositionPrior out{sol.ap_enu_m, sol.cov_enu_m2, sol.three_d, {}, {}, {}};
    for (const auto& [device, e] : ends) out.fix_errors.push_back({pb.device_names[static_cast<std::size_t>(device)], e});
    if (clock) out.clock = ApCarriedClock{epoch, pb.anchor_ns, true};
    // y's rows kP.. go to the joint's rows 3..: the joint keeps enu as 3 rows.
    const Eigen::Index m = cn + zn;
    out.joint_mean.resize(3 + m);
    out.joint_mean.head<3>() = sol.ap_enu_m;
    out.joint_mean.tail(m) = y.segment(kP, m);
    out.joint_cov = ApPriorMat::Zero(3 + m, 3 + m);
    out.joint_cov.topLeftCorner<3, 3>() = sol.cov_enu_m2;
    out.joint_cov.block(0, 3, kP, m) = cy.block(0, kP, kP, m);
    out.joint_cov.block(3, 0, m, kP) = cy.block(kP, 0, m, kP);
    const Mat tail = cy.block(kP, kP, m, m);
    out.joint_cov.bottomRightCorner(m, m) = 0.5 * (tail + tail.transpose());
    return out;
}

template Problem<4> build_problem<4>(const ApSolveInput&, const ApLocatorConfig&, double);
template Problem<5> build_problem<5>(const ApSolveInput&, const ApLocatorConfig&, double);
template ApPositionPrior next_window_prior<4>(const Problem<4>&, const Problem<4>::Vec&, const Problem<4>::Mat&,
                                              const ApSolution&, double);
template ApPositionPrior next_window_prior<5>(const Problem<5>&, const Problem<5>::Vec&, const Problem<5>::Mat&,
                                              const ApSolution&, double);

}  // namespace seampos::engine::waploc_detail
