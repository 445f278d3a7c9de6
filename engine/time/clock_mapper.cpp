#include "engine/time/clock_mapper.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "engine/estimation/kalman.hpp"

namespace seampos::engine {

namespace {

constexpr std::int64_t kNs = hal::kNsPerSecond;
constexpr std::int64_t kDoubledBelowNs = kNs / 2;
constexpr std::size_t kEdgesKept = 8;
constexpr std::int64_t kSecondsPerDay = 86'400;
// Plausible ranges: a monotonic clock under ~36 years of uptime, a UTC time
// between 1980 (GPS epoch) and 2200. Outside them the sums below could overflow.
constexpr std::int64_t kMonoMaxNs = std::int64_t{1} << 60;
constexpr std::int64_t kUtcMinNs = 315'964'800 * kNs;
constexpr std::int64_t kUtcMaxNs = 7'258'118'400 * kNs;

bool plausible_mono(hal::MonoTime t) { return hal::to_ns(t) >= 0 && hal::to_ns(t) <= kMonoMaxNs; }

// Floor division, so times before 1970 (or a device's negative monotonic
// readings in tests) still label the second they fall in.
std::int64_t floor_div(std::int64_t a, std::int64_t b) {
    std::int64_t q = a / b;
    if ((a % b != 0) && ((a < 0) != (b < 0))) --q;
    return q;
}

std::int64_t round_to_second(std::int64_t t_ns) { return floor_div(t_ns + kNs / 2, kNs); }

// Leap seconds are inserted or removed only at the end of a UTC day, so a
// one-second disagreement there is trusted at once; elsewhere it needs confirming.
bool at_day_boundary(std::int64_t label_s) {
    const std::int64_t sod = label_s - floor_div(label_s, kSecondsPerDay) * kSecondsPerDay;
    return sod == 0 || sod == kSecondsPerDay - 1;
}

}  // namespace

ClockMapper::ClockMapper(ClockMapperConfig config) : config_(config) {}

void ClockMapper::note_event(hal::MonoTime t) {
    t_last_event_ = t_last_event_ ? std::max(*t_last_event_, t) : t;
}

void ClockMapper::fold_offset() {
    const auto whole = static_cast<std::int64_t>(std::llround(x_(0)));
    anchor_utc_ += hal::Duration{whole};
    x_(0) -= static_cast<double>(whole);
}

void ClockMapper::predict_to(hal::MonoTime t) {
    const hal::Duration dt = t - t_k_;
    if (dt == hal::Duration::zero()) return;
    const double dt_s = hal::seconds_of(dt);
    const Eigen::Matrix2d f = clock_model::transition_jacobian(dt_s);
    x_ = clock_model::transition(x_, dt_s);
    p_ = kalman_predict_covariance<2>(p_, f, clock_model::process_noise(dt_s, config_.noise));
    anchor_utc_ += dt;  // the anchor follows t_k, so x_(0) stays a small residual
    t_k_ = t;
    fold_offset();
}

// z − h(x) for an observed UTC time at t_k: integer parts first, so the double
// only ever holds the residual.
double ClockMapper::innovation_ns(hal::UtcTime z_utc) const {
    return static_cast<double>((z_utc - anchor_utc_).count()) - clock_model::measurement(x_);
}

// Gated Kalman update (engine/estimation/kalman.hpp); false when gated.
bool ClockMapper::update(double innovation, double r_ns2) {
    if (kalman_update<2>(x_, p_, clock_model::measurement_jacobian(), innovation, r_ns2, config_.gate_chi2).rejected) {
        ++counters_.gated;
        return false;
    }
    fold_offset();
    return true;
}

double ClockMapper::predicted_sigma_ns(hal::MonoTime t) const {
    const double dt_s = hal::seconds_of(t - t_k_);
    const Eigen::Matrix2d f = clock_model::transition_jacobian(dt_s);
    const Eigen::Matrix2d p = kalman_predict_covariance<2>(p_, f, clock_model::process_noise(dt_s, config_.noise));
    return std::sqrt(std::max(p(0, 0), 0.0));
}

std::optional<std::int64_t> ClockMapper::predicted_label(hal::MonoTime t) const {
    if (mode_ != Mode::Pps || predicted_sigma_ns(t) > config_.label_sigma_max_ns) {
        return std::nullopt;
    }
    const hal::Duration dt = t - t_k_;
    const double residual_ns = x_(0) + x_(1) * hal::seconds_of(dt);
    return round_to_second(hal::to_ns(anchor_utc_ + dt) + std::llround(residual_ns));
}

// Re-initialises the offset on a labelled edge; a rate learnt before (from
// NMEA, or from PPS before an unlock) is kept, since latency does not bias it.
void ClockMapper::start_pps(hal::MonoTime t, std::int64_t label_s) {
    reanchor(t, hal::utc_from_ns(label_s * kNs), config_.pps_sigma_ns, Mode::Pps);
}

// Restarts the offset at `anchor_utc` observed at `t` (sigma `offset_sigma_ns`),
// keeping a rate already learnt (predicted to t) or starting it at zero.
void ClockMapper::reanchor(hal::MonoTime t, hal::UtcTime anchor_utc, double offset_sigma_ns, Mode mode) {
    if (rate_known_) {
        predict_to(t);
    } else {
        x_(1) = 0.0;
        p_(1, 1) = config_.initial_rate_sigma_ppb * config_.initial_rate_sigma_ppb;
    }
    t_k_ = t;
    anchor_utc_ = anchor_utc;
    x_(0) = 0.0;
    p_(0, 0) = offset_sigma_ns * offset_sigma_ns;
    p_(0, 1) = p_(1, 0) = 0.0;
    rate_known_ = true;
    mode_ = mode;
    consecutive_gated_ = 0;
}

// False when the edge was gated.
bool ClockMapper::pps_update(hal::MonoTime t, std::int64_t label_s) {
    if (mode_ != Mode::Pps) {
        start_pps(t, label_s);
        return true;
    }
    predict_to(t);
    const double r = config_.pps_sigma_ns * config_.pps_sigma_ns;
    if (update(innovation_ns(hal::utc_from_ns(label_s * kNs)), r)) {
        consecutive_gated_ = 0;
        return true;
    }
    // A gated edge is forgotten, so a spurious edge cannot make the next good one "doubled".
    if (!edges_.empty() && edges_.back().t == t) edges_.pop_back();
    if (++consecutive_gated_ >= config_.unlock_after_gated) {
        // The labels no longer fit (e.g. a suspend stopped CLOCK_MONOTONIC while
        // UTC ran on): relabel from the next NMEA time.
        ++counters_.unlocks;
        mode_ = Mode::None;
        consecutive_gated_ = 0;
        edges_.clear();
    }
    return false;
}

void ClockMapper::apply_step(hal::MonoTime t, std::int64_t step_s) {
    anchor_utc_ += hal::Duration{step_s * kNs};
    for (Edge& e : edges_) {
        if (e.t >= t && e.label_s) *e.label_s += step_s;
    }
    last_step_ = TimeStep{t, step_s * kNs};
    ++counters_.steps;
    pending_step_s_.reset();
    pending_step_count_ = 0;
}

// An NMEA time names the second of an edge already labelled: they must agree.
// A whole-second disagreement is a leap second at a day boundary (trusted at
// once), or a receiver's time correction once it repeats.
void ClockMapper::check_label(Edge& edge, std::int64_t claimed_s) {
    if (*edge.label_s == claimed_s) {
        pending_step_s_.reset();
        pending_step_count_ = 0;
        return;
    }
    ++counters_.labels_inconsistent;
    const std::int64_t delta_s = claimed_s - *edge.label_s;
    if (pending_step_s_ == delta_s) {
        ++pending_step_count_;
    } else {
        pending_step_s_ = delta_s;
        pending_step_count_ = 1;
        pending_step_t_ = edge.t;
    }
    const bool leap = (delta_s == 1 || delta_s == -1) && at_day_boundary(claimed_s);
    if (leap) pending_step_t_ = edge.t;
    if (leap || pending_step_count_ >= config_.step_confirmations) {
        apply_step(pending_step_t_, delta_s);
    }
}

// The latest accepted edge at or before t_rx, if close enough to be the one it names.
ClockMapper::Edge* ClockMapper::edge_named_by(hal::MonoTime t_rx) {
    for (auto it = edges_.rbegin(); it != edges_.rend(); ++it) {
        if (it->t > t_rx) continue;
        return ((t_rx - it->t).count() < config_.max_edge_pairing_ns) ? &*it : nullptr;
    }
    return nullptr;
}

MeasurementOutcome ClockMapper::on_pps(const hal::PpsEdge& edge) {
    const hal::MonoTime t = edge.t_assert;
    ++counters_.edges;
    if (!plausible_mono(t)) {
        ++counters_.rejected;
        return MeasurementOutcome::PpsImplausible;
    }
    if (!edges_.empty() || t_prev_edge_) {
        const hal::MonoTime last = edges_.empty() ? *t_prev_edge_ : edges_.back().t;
        const std::int64_t dt_ns = (t - last).count();
        if (dt_ns < 0) {
            ++counters_.edges_out_of_order;
            return MeasurementOutcome::PpsOutOfOrder;
        }
        if (dt_ns < kDoubledBelowNs) {
            ++counters_.edges_doubled;
            return MeasurementOutcome::PpsDoubled;
        }
    }
    count_missing(t);
    note_event(t);

    std::optional<std::int64_t> claimed;
    if (claim_ && t > claim_->t_rx && (t - claim_->t_rx).count() < config_.max_edge_pairing_ns) {
        claimed = claim_->label_s;
    }
    claim_.reset();

    edges_.push_back(Edge{t, predicted_label(t)});
    if (edges_.size() > kEdgesKept) {
        if (!edges_.front().label_s) ++counters_.edges_unlabelled;
        edges_.pop_front();
    }
    Edge& e = edges_.back();
    if (e.label_s && claimed) {
        check_label(e, *claimed);
    } else if (claimed) {
        e.label_s = claimed;
    }
    if (!e.label_s) return MeasurementOutcome::PpsUnlabelled;
    return pps_update(t, *e.label_s) ? MeasurementOutcome::Accepted : MeasurementOutcome::PpsGated;
}

// Whole seconds between this edge and the previous one (gated ones included),
// measured with the estimated rate.
void ClockMapper::count_missing(hal::MonoTime t) {
    if (t_prev_edge_) {
        const double rate = rate_known_ ? x_(1) * 1e-9 : 0.0;
        const double gap_s = hal::seconds_of(t - *t_prev_edge_) * (1.0 + rate);
        const auto n = static_cast<std::int64_t>(std::llround(gap_s));
        if (n > 1) counters_.edges_missing += static_cast<std::uint64_t>(n - 1);
    }
    t_prev_edge_ = t;
}

void ClockMapper::init_nmea(hal::MonoTime t_rx, hal::UtcTime z_utc) {
    reanchor(t_rx, z_utc, config_.nmea_latency_jitter_sigma_ns, Mode::Nmea);
}

// NMEA-only time: z = t_utc + mean latency observes utc(t_rx). Only the
// jitter enters the filter; the constant latency bias is added on output.
void ClockMapper::nmea_update(hal::MonoTime t_rx, hal::UtcTime t_utc) {
    const hal::UtcTime z = t_utc + hal::Duration{config_.nmea_latency_mean_ns};
    if (mode_ == Mode::None) {
        init_nmea(t_rx, z);
        return;
    }
    predict_to(t_rx);
    const double r = config_.nmea_latency_jitter_sigma_ns * config_.nmea_latency_jitter_sigma_ns;
    const double innov = innovation_ns(z);
    if (update(innov, r)) {
        consecutive_gated_ = 0;
        return;
    }
    const auto step_s = static_cast<std::int64_t>(std::llround(innov * 1e-9));
    const double rest_ns = innov - static_cast<double>(step_s) * 1e9;
    const double sigma_ns = std::sqrt(p_(0, 0) + r);
    if ((step_s == 1 || step_s == -1) && at_day_boundary(floor_div(hal::to_ns(t_utc), kNs)) &&
        std::abs(rest_ns) * std::abs(rest_ns) <= config_.gate_chi2 * sigma_ns * sigma_ns) {
        --counters_.gated;  // not an outlier: the leap second
        apply_step(t_rx, step_s);
        update(rest_ns, r);
        return;
    }
    if (++consecutive_gated_ >= config_.unlock_after_gated) {
        ++counters_.unlocks;
        init_nmea(t_rx, z);
    }
}

void ClockMapper::on_gnss_time(hal::MonoTime t_rx, hal::UtcTime t_utc_of_epoch) {
    const std::int64_t t_utc_ns = hal::to_ns(t_utc_of_epoch);
    ++counters_.nmea;
    if (!plausible_mono(t_rx) || t_utc_ns < kUtcMinNs || t_utc_ns > kUtcMaxNs) {
        ++counters_.rejected;
        return;
    }
    note_event(t_rx);
    const std::int64_t second_s = floor_div(t_utc_ns, kNs);

    if (config_.labelling == PpsLabelling::NmeaNamesFollowingEdge) {
        claim_ = Claim{t_rx, second_s};
    } else if (Edge* e = edge_named_by(t_rx)) {
        if (e->label_s) {
            check_label(*e, second_s);
        } else {
            e->label_s = second_s;
            pps_update(e->t, second_s);
        }
    }
    if (mode_ == Mode::Pps) {
        // PPS extrapolated so long that NMEA alone is better: fall back to it.
        const double nmea_sigma = std::hypot(config_.nmea_latency_bias_sigma_ns,
                                             config_.nmea_latency_jitter_sigma_ns);
        if (predicted_sigma_ns(t_rx) <= nmea_sigma) return;
        init_nmea(t_rx, t_utc_of_epoch + hal::Duration{config_.nmea_latency_mean_ns});
        edges_.clear();
        return;
    }
    nmea_update(t_rx, t_utc_of_epoch);
}

std::optional<ClockMapping> ClockMapper::mapping() const {
    if (mode_ == Mode::None) return std::nullopt;
    const hal::MonoTime t_ref = std::max(t_last_event_.value_or(t_k_), t_k_);
    const hal::Duration dt = t_ref - t_k_;
    const double dt_s = hal::seconds_of(dt);
    const Eigen::Matrix2d f = clock_model::transition_jacobian(dt_s);
    const Eigen::Vector2d x = clock_model::transition(x_, dt_s);
    const Eigen::Matrix2d p = f * p_ * f.transpose() + clock_model::process_noise(dt_s, config_.noise);

    ClockMapping m;
    m.quality = mode_ == Mode::Pps ? TimeQuality::Pps : TimeQuality::Nmea;
    m.t_ref = t_ref;
    const auto whole = static_cast<std::int64_t>(std::llround(x(0)));
    // UTC − monotonic: the two clocks meet only here, as integer nanoseconds.
    m.offset_ns = hal::to_ns(anchor_utc_ + dt) + whole - hal::to_ns(t_ref);
    m.frac_ns = x(0) - static_cast<double>(whole);
    m.rate_ppb = x(1);
    m.cov_ns_ppb = p;
    m.sigma_rate_ppb = std::sqrt(std::max(p(1, 1), 0.0));
    m.bias_sigma_ns = mode_ == Mode::Nmea ? config_.nmea_latency_bias_sigma_ns : 0.0;
    m.noise = config_.noise;
    m.last_step = last_step_;
    m.sigma_ns = m.sigma_at_ns(m.t_ref);
    return m;
}

std::optional<MappedTime> ClockMapper::to_utc(hal::MonoTime t) const {
    const auto m = mapping();
    if (!m) return std::nullopt;
    return m->map(t);
}

}  // namespace seampos::engine
