#include "engine/wifi/position.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>

#include "engine/estimation/crlb.hpp"
#include "engine/estimation/least_squares.hpp"

namespace seampos::engine {

namespace {

// T_rx − t_tx in ns as a double that stays small: the whole offset is removed in int64 first.
double corrected_ns(const BeaconTiming& b, std::int64_t offset_whole_ns, double offset_frac_ns) {
    const std::int64_t whole = hal::to_ns(b.t_rx_utc) - hal::to_ns(b.t_tx_ap) - offset_whole_ns;
    return static_cast<double>(whole) - offset_frac_ns;
}

struct Weighted {
    double var_m2;
    double res_m;
    Eigen::RowVector3d j;
};

Weighted row(const ApRangeInput& r, const Eigen::Vector3d& x, const WifiPositionConfig& c) {
    const Eigen::Vector3d pos(x(0), x(1), c.device_up_m);
    const Eigen::Vector3d u = unit_from(r.ap_enu_m, pos);
    const double var = u.dot(r.ap_cov_enu_m2 * u) + r.range_sigma_m * r.range_sigma_m;
    const double res = r.range_m - wifi_position_model::range(x, c.device_up_m, r.ap_enu_m,
                                                               c.estimate_device_bias);
    return {std::max(var, 1e-12), res,
            wifi_position_model::jacobian(x, c.device_up_m, r.ap_enu_m, c.estimate_device_bias)};
}

double cost(const std::vector<ApRangeInput>& rs, const Eigen::Vector3d& x, const WifiPositionConfig& c) {
    double s = 0.0;
    for (const auto& r : rs) {
        const Weighted w = row(r, x, c);
        s += w.res_m * w.res_m / w.var_m2;
    }
    return s;
}

// Normal equations; without the bias its row and column get a unit diagonal
// so the 3x3 system stays regular and the bias step is zero.
void normal(const std::vector<ApRangeInput>& rs, const Eigen::Vector3d& x,
            const WifiPositionConfig& c, Eigen::Matrix3d& a, Eigen::Vector3d& g) {
    a.setZero();
    g.setZero();
    for (const auto& r : rs) {
        const Weighted w = row(r, x, c);
        a += w.j.transpose() * w.j / w.var_m2;
        g += w.j.transpose() * w.res_m / w.var_m2;
    }
    if (!c.estimate_device_bias) a(2, 2) = 1.0;
}

// The device's solve for the shared Levenberg-Marquardt (no robust loss).
struct DeviceProblem {
    using Vec = Eigen::Vector3d;
    using Mat = Eigen::Matrix3d;
    const std::vector<ApRangeInput>* ranges;
    const WifiPositionConfig* config;

    double cost(const Vec& x, RobustLoss /*loss*/) const { return engine::cost(*ranges, x, *config); }
    void normal(const Vec& x, RobustLoss /*loss*/, Mat& a, Vec& g) const { engine::normal(*ranges, x, *config, a, g); }
};

}  // namespace

std::optional<ApRangeInput> synced_range(const BeaconTiming& beacon, const ApClockState& clock,
                                         const ClockNoise& noise, const Eigen::Vector3d& ap_enu_m,
                                         const Eigen::Matrix3d& ap_cov_enu_m2) {
    if (clock.includes_propagation) return std::nullopt;
    const OffsetAt o = offset_at(clock, beacon.t_rx_utc, noise);
    const double tx = beacon.tx_sigma_ns.value_or(1.0);
    const double offset_var_ns2 = o.sigma_ns * o.sigma_ns + clock.propagation_sigma_ns * clock.propagation_sigma_ns;
    const double var_ns2 = beacon.t_rx_sigma_ns * beacon.t_rx_sigma_ns + tx * tx + offset_var_ns2;
    return ApRangeInput{ap_enu_m, ap_cov_enu_m2, corrected_ns(beacon, o.whole_ns, o.frac_ns) * kMPerNs,
                        std::sqrt(var_ns2) * kMPerNs, std::sqrt(offset_var_ns2) * kMPerNs, 0.0};
}

ApRangeInput utc_clock_range(const BeaconTiming& beacon, double offset_sigma_ns, const Eigen::Vector3d& ap_enu_m,
                             const Eigen::Matrix3d& ap_cov_enu_m2) {
    const double tx = beacon.tx_sigma_ns.value_or(1.0);
    const double var_ns2 = beacon.t_rx_sigma_ns * beacon.t_rx_sigma_ns + tx * tx + offset_sigma_ns * offset_sigma_ns;
    return ApRangeInput{ap_enu_m, ap_cov_enu_m2, corrected_ns(beacon, 0, 0.0) * kMPerNs, std::sqrt(var_ns2) * kMPerNs,
                        offset_sigma_ns * kMPerNs, 0.0};
}

std::optional<ApRangeInput> synced_range(const BeaconTiming& beacon, const ApSolution& ap) {
    if (!ap.valid) return std::nullopt;
    const double dt_s = static_cast<double>(hal::to_ns(beacon.t_rx_utc) - hal::to_ns(ap.t0_utc)) * 1e-9;
    const double bias_m = ap.b0_m + ap.b1_mps * dt_s;
    const Eigen::Vector2d j(1.0, dt_s);
    const double bias_var = j.dot(ap.cov_state.bottomRightCorner<2, 2>() * j) + ap.clock_error_var_m2;
    const double tx = beacon.tx_sigma_ns.value_or(1.0);
    const double timing_var = (beacon.t_rx_sigma_ns * beacon.t_rx_sigma_ns + tx * tx) * kMPerNs * kMPerNs;
    const double range = corrected_ns(beacon, ap.bias_anchor_ns, 0.0) * kMPerNs - bias_m;
    // The AP's position and its bias are correlated in cov_state; passing the
    // position block and the bias variance separately ignores that (docs/waploc.md).
    return ApRangeInput{ap.ap_enu_m, ap.cov_enu_m2, range, std::sqrt(timing_var + bias_var), std::sqrt(bias_var), 0.0};
}

namespace {

// Of ranges i and j, the covariance of their common parts.
double common_covariance(const ApRangeInput& a, const ApRangeInput& b, double dt_s) {
    const double tau = std::max(a.common_correlation_s, b.common_correlation_s);
    const double rho = tau > 0.0 ? std::exp(-std::abs(dt_s) / tau) : 1.0;
    return rho * a.common_sigma_m * b.common_sigma_m;
}

}  // namespace

ApRangeInput combine_window_ranges(const std::vector<ApRangeInput>& ranges, const std::vector<hal::UtcTime>& t_utc) {
    using WindowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxWindowRanges, kMaxWindowRanges>;
    using WindowVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxWindowRanges, 1>;
    const std::size_t n = std::min(ranges.size(), kMaxWindowRanges);
    const std::size_t first = ranges.size() - n;
    const auto idx = [&](Eigen::Index i) { return first + static_cast<std::size_t>(i); };
    const auto size = static_cast<Eigen::Index>(n);
    WindowMatrix cov(size, size);
    WindowVector r(size);
    for (Eigen::Index i = 0; i < size; ++i) {
        const ApRangeInput& a = ranges[idx(i)];
        r(i) = a.range_m;
        for (Eigen::Index j = 0; j < size; ++j) {
            const double dt_s = static_cast<double>((t_utc[idx(i)] - t_utc[idx(j)]).count()) * 1e-9;
            cov(i, j) = common_covariance(a, ranges[idx(j)], dt_s);
        }
        // Its own variance; a common part above the total (rounding) leaves a floor.
        const double own = a.range_sigma_m * a.range_sigma_m - a.common_sigma_m * a.common_sigma_m;
        cov(i, i) += std::max(own, 1e-6 * a.range_sigma_m * a.range_sigma_m + 1e-12);
    }
    const WindowVector w = cov.ldlt().solve(WindowVector::Ones(size));
    ApRangeInput out = ranges.back();
    const double info = w.sum();
    if (!(info > 0.0) || !w.allFinite()) return out;
    out.range_m = w.dot(r) / info;
    out.range_sigma_m = std::sqrt(1.0 / info);
    return out;
}

namespace wifi_position_model {

double range(const Eigen::Vector3d& x, double up_m, const Eigen::Vector3d& ap_m, bool with_bias) {
    return (Eigen::Vector3d(x(0), x(1), up_m) - ap_m).norm() + (with_bias ? x(2) : 0.0);
}

Eigen::RowVector3d jacobian(const Eigen::Vector3d& x, double up_m, const Eigen::Vector3d& ap_m,
                            bool with_bias) {
    const Eigen::Vector3d u = unit_from(ap_m, Eigen::Vector3d(x(0), x(1), up_m));
    return {u(0), u(1), with_bias ? 1.0 : 0.0};
}

}  // namespace wifi_position_model

WifiPositionSolution locate_device(const std::vector<ApRangeInput>& ranges,
                                   const WifiPositionConfig& config,
                                   const std::optional<Eigen::Vector2d>& initial_en_m) {
    WifiPositionSolution out;
    const std::size_t need = config.estimate_device_bias ? 4 : 3;
    if (ranges.size() < need) return out;
    Eigen::Vector3d x = Eigen::Vector3d::Zero();
    if (initial_en_m) {
        x.head<2>() = *initial_en_m;
    } else {
        for (const auto& r : ranges) x.head<2>() += r.ap_enu_m.head<2>();
        x.head<2>() /= static_cast<double>(ranges.size());
        x.head<2>() += Eigen::Vector2d(1.0, 1.0);  // off the centroid: it may be an AP
    }
    const DeviceProblem pb{&ranges, &config};
    const LmResult lm = levenberg_marquardt(pb, RobustLoss::None, x, {config.max_iterations, config.tolerance_m, 2});
    out.iterations = lm.iterations;
    out.converged = lm.converged;
    const auto cov_or = solution_covariance(pb, x, RobustLoss::None);
    if (!cov_or || !x.allFinite()) return out;
    const Eigen::Matrix3d& cov = *cov_or;
    out.valid = true;
    out.enu_m = {x(0), x(1), config.device_up_m};
    out.cov_enu_m2.setZero();
    out.cov_enu_m2.topLeftCorner<2, 2>() = cov.topLeftCorner<2, 2>();
    out.cov_enu_m2(2, 2) = config.assumed_up_sigma_m * config.assumed_up_sigma_m;
    if (config.estimate_device_bias) {
        out.bias_m = x(2);
        out.bias_sigma_m = std::sqrt(cov(2, 2));
    }
    std::vector<Eigen::Vector3d> aps;
    double sum2 = 0.0;
    for (const auto& r : ranges) {
        aps.push_back(r.ap_enu_m);
        const double res = row(r, x, config).res_m;
        sum2 += res * res;
    }
    out.residual_rms_m = std::sqrt(sum2 / static_cast<double>(ranges.size()));
    out.used = ranges.size();
    const auto b = config.estimate_device_bias
                       ? crlb::pseudorange_bound(aps, out.enu_m, std::vector<double>(aps.size(), 1.0), 2)
                       : crlb::toa_bound(aps, out.enu_m, std::vector<double>(aps.size(), 1.0), 2);
    out.hdop = b.horizontal_rmse_m;
    return out;
}

Fix wifi_fix_of(const WifiPositionSolution& s, const std::string& device, hal::MonoTime t_mono,
                hal::UtcTime t_utc, const LocalFrame& frame) {
    Fix fix;
    fix.device = device;
    fix.t_mono = t_mono;
    fix.t_utc = t_utc;
    fix.mode = hal::FixMode::Fix2D;
    fix.source = FixSource::Wifi;
    const Geodetic g = frame.to_geodetic(s.enu_m);
    fix.lat_deg = g.lat_deg;
    fix.lon_deg = g.lon_deg;
    fix.enu_m = s.enu_m;
    fix.cov_enu_m2 = s.cov_enu_m2;
    return fix;
}

}  // namespace seampos::engine
