#include "engine/wifi/ap_tracker.hpp"

#include <algorithm>
#include <cmath>

#include "engine/estimation/geometry.hpp"
#include "engine/estimation/kalman.hpp"
#include "engine/wifi/sync.hpp"

namespace seampos::engine {

namespace ap_tracker_model {

double pseudorange(const Eigen::Vector4d& x, double ap_up_m, const Eigen::Vector3d& rx_m) {
    return (rx_m - Eigen::Vector3d(x(0), x(1), ap_up_m)).norm() + x(2);
}

Eigen::RowVector4d jacobian(const Eigen::Vector4d& x, double ap_up_m, const Eigen::Vector3d& rx_m) {
    const Eigen::Vector3d u = unit_from(Eigen::Vector3d(x(0), x(1), ap_up_m), rx_m);
    return {-u(0), -u(1), 1.0, 0.0};
}

Eigen::Matrix4d transition(double dt_s) {
    Eigen::Matrix4d f = Eigen::Matrix4d::Identity();
    f(2, 3) = dt_s;
    return f;
}

// The clock block is engine/time's integrated power-law model in metres
// (1 ns = c·1e-9 m, 1 ppb = c·1e-9 m/s); the AP does not move.
Eigen::Matrix4d process_noise(double dt_s, const ClockNoise& noise) {
    Eigen::Matrix4d q = Eigen::Matrix4d::Zero();
    q.bottomRightCorner<2, 2>() = clock_model::process_noise(std::abs(dt_s), noise) * (kMPerNs * kMPerNs);
    return q;
}

}  // namespace ap_tracker_model

ApTracker::ApTracker(const ApSolution& lock, hal::UtcTime t_lock_utc, ApTrackerConfig config)
    : config_(config), base_(lock), t_(t_lock_utc), ap_up_m_(lock.ap_enu_m.z()) {
    const double dt = hal::seconds_between(lock.t0_utc, t_lock_utc);
    x_ << lock.ap_enu_m.x(), lock.ap_enu_m.y(), lock.b0_m + lock.b1_mps * dt, lock.b1_mps;
    // The lock's [e, n, b0, b1] covariance carried to t_lock (b = b0 + b1·dt).
    Eigen::Matrix4d a = Eigen::Matrix4d::Identity();
    a(2, 3) = dt;
    const Eigen::Matrix4d carried = a * lock.cov_state * a.transpose();
    const double s2 = config_.start_position_sigma_m * config_.start_position_sigma_m;
    p_.setZero();
    p_(0, 0) = std::max(carried(0, 0), s2);
    p_(1, 1) = std::max(carried(1, 1), s2);
    p_(2, 2) = carried(2, 2) + 2.0 * s2;  // the bias absorbs the position's range error
    p_(3, 3) = carried(3, 3);
}

void ApTracker::predict_to(hal::UtcTime t) {
    const double dt = hal::seconds_between(t_, t);
    if (dt <= 0.0) return;
    kalman_predict<4>(x_, p_, ap_tracker_model::transition(dt), ap_tracker_model::process_noise(dt, config_.clock));
    t_ = t;
}

TrackOutcome ApTracker::update(const ApObservation& obs) {
    const hal::UtcTime t = obs.t_rx_utc;
    if (hal::seconds_between(t, t_) > config_.max_step_back_s) {
        ++counters_.out_of_order;
        return TrackOutcome::OutOfOrder;
    }
    predict_to(t);
    // A slightly older pseudorange (a peer's, delivered after our own) sees the
    // bias as it was then: b + b1·dt with dt < 0 (its process noise is ignored).
    const double dt_back = std::min(0.0, hal::seconds_between(t_, t));
    const Eigen::Vector3d rx = obs.rx_enu_m + obs.rx_offset_m;
    const double p_m = static_cast<double>(hal::to_ns(t) - hal::to_ns(obs.t_tx_ap) - base_.bias_anchor_ns) * kMPerNs;
    Eigen::RowVector4d h = ap_tracker_model::jacobian(x_, ap_up_m_, rx);
    h(3) = dt_back;
    const Eigen::Vector3d u(-h(0), -h(1), 0.0);
    const double timing_ns2 = obs.t_rx_sigma_ns * obs.t_rx_sigma_ns + obs.tx_sigma_ns * obs.tx_sigma_ns;
    const auto last = last_by_device_.find(obs.device);
    const double since_s = last == last_by_device_.end() ? config_.fix_error_correlation_s
                                                         : std::abs(hal::seconds_between(last->second, t));
    const double inflation =
        config_.fix_error_correlation_s > 0.0
            ? std::clamp(config_.fix_error_correlation_s / std::max(since_s, 1e-3), 1.0, 1e4)
            : 1.0;
    last_by_device_[obs.device] = t;
    const double r = timing_ns2 * kMPerNs * kMPerNs + inflation * u.dot(obs.rx_cov_enu_m2 * u);
    const double innovation = p_m - ap_tracker_model::pseudorange(x_, ap_up_m_, rx) - x_(3) * dt_back;
    if (kalman_update<4>(x_, p_, h, innovation, r, config_.gate_chi2).rejected) {
        ++counters_.gated;
        if (++consecutive_gated_ >= config_.relock_after_gated) {
            lost_ = true;
            ++counters_.lost;
            return TrackOutcome::Lost;
        }
        return TrackOutcome::Gated;
    }
    consecutive_gated_ = 0;
    ++counters_.updates;
    ++used_;
    return TrackOutcome::Updated;
}

ApSolution ApTracker::solution() const {
    ApSolution s = base_;
    s.ap_enu_m = {x_(0), x_(1), ap_up_m_};
    s.cov_enu_m2.setZero();
    s.cov_enu_m2.topLeftCorner<2, 2>() = p_.topLeftCorner<2, 2>();
    s.cov_enu_m2(2, 2) = base_.cov_enu_m2(2, 2);
    s.cov_state = p_;
    s.t0_utc = t_;
    s.b0_m = x_(2);
    s.b1_mps = x_(3);
    s.pseudorange_count = base_.pseudorange_count + used_;
    s.valid = !lost_ && x_.allFinite();
    return s;
}

}  // namespace seampos::engine
