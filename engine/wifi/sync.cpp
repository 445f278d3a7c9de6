#include "engine/wifi/sync.hpp"

#include <algorithm>
#include <cmath>

#include "engine/estimation/kalman.hpp"

namespace seampos::engine {

namespace {

constexpr double kNsPerS = 1e9;
// 1 µs TSF truncation: uniform over one microsecond.
const double kTsfSigmaNs = 1000.0 / std::sqrt(12.0);

// Splits a double number of ns into a whole part and a remainder in [-0.5, 0.5].
std::int64_t whole_of(double ns) { return static_cast<std::int64_t>(std::llround(ns)); }

}  // namespace

const char* to_string(SyncOutcome o) {
    switch (o) {
        case SyncOutcome::Started: return "started";
        case SyncOutcome::Updated: return "updated";
        case SyncOutcome::Gated: return "gated";
        case SyncOutcome::OutOfOrder: return "out_of_order";
    }
    return "unknown";
}

std::optional<BeaconTiming> beacon_timing(const hal::WifiBeacon& beacon,
                                          const ClockMapping& mapping) {
    BeaconTiming out;
    const MappedTime rx = mapping.map(beacon.t_rx);
    out.t_rx_utc = rx.t_utc;
    out.t_rx_sigma_ns = rx.sigma_ns;
    if (!std::isfinite(rx.sigma_ns)) return std::nullopt;
    if (beacon.t_tx_ap) {
        out.t_tx_ap = *beacon.t_tx_ap;
    } else {
        // The TSF counts whole microseconds: its mid-point is the unbiased estimate.
        out.t_tx_ap = hal::ap_tsf_from_ns(static_cast<std::int64_t>(beacon.tsf_us) * 1000 + 500);
        out.tx_sigma_ns = kTsfSigmaNs;
    }
    return out;
}

double ApClockState::offset_sigma_ns() const { return std::sqrt(std::max(cov_ns_ppb(0, 0), 0.0)); }
double ApClockState::rate_sigma_ppb() const { return std::sqrt(std::max(cov_ns_ppb(1, 1), 0.0)); }

OffsetAt offset_at(const ApClockState& state, hal::UtcTime t, const ClockNoise& noise) {
    const double dt_s = hal::seconds_of(hal::to_ns(t) - hal::to_ns(state.t_utc));
    const double delta_ns = state.offset_frac_ns + state.rate_ppb * dt_s;
    const Eigen::Matrix2d f = clock_model::transition_jacobian(dt_s);
    const Eigen::Matrix2d p = kalman_predict_covariance<2>(state.cov_ns_ppb, f, clock_model::process_noise(dt_s, noise));
    const std::int64_t whole = whole_of(delta_ns);
    return {state.offset_ns + whole, delta_ns - static_cast<double>(whole),
            std::sqrt(std::max(p(0, 0), 0.0))};
}

namespace sync_model {

double measurement(const Eigen::Vector2d& x, double range_m) {
    return x(0) + range_m / kSpeedOfLightMps * kNsPerS;
}

Eigen::RowVector2d measurement_jacobian() { return {1.0, 0.0}; }

double measurement_variance(double t_rx_sigma_ns, double tx_sigma_ns, double range_sigma_m) {
    const double range_ns = range_sigma_m / kSpeedOfLightMps * kNsPerS;
    return t_rx_sigma_ns * t_rx_sigma_ns + tx_sigma_ns * tx_sigma_ns + range_ns * range_ns;
}

}  // namespace sync_model

ApClockSync::ApClockSync(ApClockSyncConfig config) : config_(config) {}

// Restart when the filter has nothing to carry over: a long gap (the offset
// has diffused beyond use; the rate is kept), a due or requested resync, or
// the propagation knowledge changing meaning of the state.
bool ApClockSync::needs_restart(hal::UtcTime t) {
    if (!started_) return true;
    if (hal::seconds_of(t - t_k_) > config_.max_gap_s) {
        ++counters_.gap_restarts;
        return true;
    }
    const bool due = config_.resync_interval_s > 0.0 &&
                     hal::seconds_of(t - t_start_) >= config_.resync_interval_s;
    if (due || resync_requested_) {
        ++counters_.resyncs;
        return true;
    }
    return false;
}

SyncOutcome ApClockSync::on_beacon(const BeaconTiming& b) {
    ++counters_.beacons;
    const hal::UtcTime t = b.t_rx_utc;
    if (started_ && t < t_k_) {
        ++counters_.out_of_order;
        return SyncOutcome::OutOfOrder;
    }
    const bool known = b.range_m.has_value();
    const double range_m = b.range_m.value_or(0.0);
    const double range_sigma_m = known ? b.range_sigma_m : config_.unknown_range_sigma_m;
    const double r_ns2 = sync_model::measurement_variance(
        b.t_rx_sigma_ns, b.tx_sigma_ns.value_or(config_.tx_sigma_ns), range_sigma_m);
    const double propagation_sigma_ns = known ? b.range_sigma_m / kSpeedOfLightMps * kNsPerS : 0.0;
    // y = T_rx − t_tx − d/c in whole ns plus the sub-ns propagation part.
    const std::int64_t y_whole_ns = hal::to_ns(t) - hal::to_ns(b.t_tx_ap);
    const double prop_ns = range_m / kSpeedOfLightMps * kNsPerS;
    const bool meaning_changed = started_ && known != propagation_known_;
    if (meaning_changed || needs_restart(t)) {
        if (started_) ++counters_.restarts;
        start(t, y_whole_ns, r_ns2, known);
        x_(0) = -prop_ns;
        propagation_sigma_ns_ = propagation_sigma_ns;
        record_phase(t, y_whole_ns, -prop_ns);
        return SyncOutcome::Started;
    }
    predict_to(t);
    const double z_rel_ns = static_cast<double>(y_whole_ns - anchor_ns_);
    const double innovation = z_rel_ns - sync_model::measurement(x_, range_m);
    if (!update(innovation, r_ns2)) {
        ++counters_.gated;
        if (++consecutive_gated_ >= config_.restart_after_gated) {
            ++counters_.gated_restarts;
            ++counters_.restarts;
            start(t, y_whole_ns, r_ns2, known);
            x_(0) = -prop_ns;
            record_phase(t, y_whole_ns, -prop_ns);
            return SyncOutcome::Started;
        }
        return SyncOutcome::Gated;
    }
    consecutive_gated_ = 0;
    ++counters_.updates;
    ++updates_since_start_;
    propagation_sigma_ns_ = propagation_sigma_ns;
    rate_known_ = true;  // two beacons since the start fix a rate
    record_phase(t, y_whole_ns, -prop_ns);
    return SyncOutcome::Updated;
}

// The offset restarts from this beacon; the rate is kept (with its predicted
// covariance) once one has been estimated, since a crystal's rate outlives a
// gap or a resync far better than its phase does.
void ApClockSync::start(hal::UtcTime t, std::int64_t y_ns, double r_ns2, bool propagation_known) {
    const double dt_s = started_ ? hal::seconds_of(t - t_k_) : 0.0;
    double rate = 0.0;
    double rate_var = config_.initial_rate_sigma_ppb * config_.initial_rate_sigma_ppb;
    if (started_ && rate_known_) {
        const Eigen::Matrix2d q = clock_model::process_noise(dt_s, config_.noise);
        rate = x_(1);
        rate_var = std::min(p_(1, 1) + q(1, 1), rate_var);
    }
    started_ = true;
    resync_requested_ = false;
    propagation_known_ = propagation_known;
    t_k_ = t;
    t_start_ = t;
    anchor_ns_ = y_ns;
    x_ << 0.0, rate;
    p_ << r_ns2, 0.0, 0.0, rate_var;
    updates_since_start_ = 0;
    consecutive_gated_ = 0;
}

void ApClockSync::predict_to(hal::UtcTime t) {
    const double dt_s = hal::seconds_of(t - t_k_);
    const Eigen::Matrix2d f = clock_model::transition_jacobian(dt_s);
    x_ = clock_model::transition(x_, dt_s);
    p_ = kalman_predict_covariance<2>(p_, f, clock_model::process_noise(dt_s, config_.noise));
    t_k_ = t;
    // Fold the whole ns of the offset into the anchor so x_(0) stays small.
    const std::int64_t whole = whole_of(x_(0));
    anchor_ns_ += whole;
    x_(0) -= static_cast<double>(whole);
}

// Gated Kalman update (engine/estimation/kalman.hpp). False when gated; the
// state is then unchanged.
bool ApClockSync::update(double innovation_ns, double r_ns2) {
    return !kalman_update<2>(x_, p_, sync_model::measurement_jacobian(), innovation_ns, r_ns2, config_.gate_chi2)
                .rejected;
}

void ApClockSync::record_phase(hal::UtcTime t, std::int64_t y_ns, double y_frac_ns) {
    phase_.push_back({t, y_ns, y_frac_ns});
    while (phase_.size() > config_.allan_samples) phase_.pop_front();
}

std::optional<ApClockState> ApClockSync::state() const {
    if (!started_) return std::nullopt;
    ApClockState s;
    s.t_utc = t_k_;
    const std::int64_t whole = whole_of(x_(0));
    s.offset_ns = anchor_ns_ + whole;
    s.offset_frac_ns = x_(0) - static_cast<double>(whole);
    s.rate_ppb = x_(1);
    s.cov_ns_ppb = p_;
    s.includes_propagation = !propagation_known_;
    s.updates_since_start = updates_since_start_;
    s.propagation_sigma_ns = propagation_sigma_ns_;
    return s;
}

// UTC = t_ap + offset(UTC); the offset changes by rate·Δt ≪ 1 ns over the
// difference between t_ap and UTC near the epoch, so one evaluation suffices
// (docs/sync.md).
std::optional<MappedTime> ApClockSync::ap_to_utc(hal::ApTsfTime t_ap) const {
    const auto s = state();
    if (!s) return std::nullopt;
    // AP clock + (UTC − AP clock) is UTC: the domains cross here, in integer ns.
    const std::int64_t t_ap_ns = hal::to_ns(t_ap);
    const std::int64_t guess_ns = t_ap_ns + s->offset_ns;
    const OffsetAt o = offset_at(*s, hal::utc_from_ns(guess_ns), config_.noise);
    const std::int64_t frac_whole = whole_of(o.frac_ns);
    return MappedTime{hal::utc_from_ns(t_ap_ns + o.whole_ns + frac_whole), o.sigma_ns};
}

// The phase series must be evenly spaced: τ0 is the median spacing of the kept
// samples and the report uses the latest run whose spacings stay within ±50%
// of it (a missed beacon or a restart gap ends the run).
std::vector<allan::AdevPoint> ApClockSync::allan_report() const {
    if (phase_.size() < 3) return {};
    std::vector<std::int64_t> gaps;
    gaps.reserve(phase_.size() - 1);
    for (std::size_t i = 1; i < phase_.size(); ++i) gaps.push_back((phase_[i].t - phase_[i - 1].t).count());
    std::vector<std::int64_t> sorted = gaps;
    std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(sorted.size() / 2),
                     sorted.end());
    const std::int64_t tau0_ns = sorted[sorted.size() / 2];
    if (tau0_ns <= 0) return {};
    std::size_t first = phase_.size() - 1;
    while (first > 0) {
        const std::int64_t g = gaps[first - 1];
        if (2 * g < tau0_ns || 2 * g > 3 * tau0_ns) break;
        --first;
    }
    std::vector<double> x_s;
    x_s.reserve(phase_.size() - first);
    const std::int64_t y0 = phase_[first].y_ns;
    for (std::size_t i = first; i < phase_.size(); ++i) {
        x_s.push_back((static_cast<double>(phase_[i].y_ns - y0) + phase_[i].y_frac_ns) * 1e-9);
    }
    return allan::overlapping_adev_octaves(x_s, hal::seconds_of(tau0_ns));
}

}  // namespace seampos::engine
