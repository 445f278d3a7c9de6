// engine/shared_clock: one reference clock's offset shared by many APs
// (see shared_clock.hpp and docs/waploc.md "APs on one reference clock").
#include "engine/wifi/shared_clock.hpp"

#include <algorithm>
#include <cmath>

#include "engine/wifi/sync.hpp"

namespace seampos::engine {

namespace {

// White FM's random walk of one clock's phase over dt_s, ns².
double wander_ns2(const ClockNoise& clock, double dt_s) { return clock.h0 / 2.0 * std::abs(dt_s) * 1e18; }

}  // namespace

// Posterior ∝ prior × data: with a prior on b0 alone, the posterior's b0
// information is the prior's plus the data's (the Schur complement of the
// data's information onto b0), so the data's part is their difference.
std::optional<SharedClockMessage> shared_clock_message(const ApSolution& s) {
    if (!s.valid || !s.set_once_offset_prior || !s.cov_state.allFinite()) return std::nullopt;
    const ApOffsetPrior& given = *s.set_once_offset_prior;
    const double post_var = s.cov_state(2, 2) * kNsPerM * kNsPerM;
    const double prior_var = given.sigma_ns * given.sigma_ns;
    if (!(post_var > 0.0) || !(prior_var > 0.0)) return std::nullopt;
    const double data_info = 1.0 / post_var - 1.0 / prior_var;
    if (!(data_info > kMinMessageInformation / prior_var)) return std::nullopt;
    const double post_mean = static_cast<double>(s.bias_anchor_ns) + s.offset_rel_ns(s.t0_utc);
    SharedClockMessage m;
    m.t_utc = s.t0_utc;
    m.utc_minus_ap_ns = (post_mean / post_var - given.utc_minus_ap_ns / prior_var) / data_info;
    m.var_ns2 = 1.0 / data_info;
    m.rate_ns_per_s = s.b1_mps * kNsPerM;
    m.rate_var_ns2_per_s2 = std::max(0.0, s.cov_state(3, 3)) * kNsPerM * kNsPerM;
    return m;
}

// The messages share the devices' fix errors (one phone's fixes enter every
// AP's data), which they do not carry: they are fused by covariance
// intersection, consistent whatever their correlation, with equal weights
// rather than the minimum-variance ones (which take the single most confident
// message, and a linearised σ can be too small). The base prior is
// independent of them and is added in full.
SharedClockPrior shared_clock_prior(const ApOffsetPrior& base, hal::UtcTime t0_utc,
                                    const std::vector<SharedClockMessage>& others, const SharedClockModel& model) {
    SharedClockPrior out{base, 0, 0};
    const double base_var = base.sigma_ns * base.sigma_ns;
    if (!(base_var > 0.0)) return out;
    const double departure_ns2 = 2.0 * model.reference_sigma_ns * model.reference_sigma_ns;
    double info_sum = 0.0;
    double weighted_sum = 0.0;
    for (const SharedClockMessage& m : others) {
        const double dt_s = hal::seconds_of(t0_utc - m.t_utc);
        const double mean = m.utc_minus_ap_ns + m.rate_ns_per_s * dt_s;
        const double var = m.var_ns2 + m.rate_var_ns2_per_s2 * dt_s * dt_s + wander_ns2(model.clock, dt_s) + departure_ns2;
        if (!std::isfinite(mean) || !(var > 0.0)) continue;
        const double d = mean - base.utc_minus_ap_ns;
        if (d * d > model.gate_sigma * model.gate_sigma * (var + base_var)) {
            ++out.messages_rejected;
            continue;
        }
        info_sum += 1.0 / var;
        weighted_sum += mean / var;
        ++out.messages_used;
    }
    double info = 1.0 / base_var;
    double weighted = base.utc_minus_ap_ns / base_var;
    if (out.messages_used > 0) {
        const double w = 1.0 / static_cast<double>(out.messages_used);  // the intersection's equal weights
        info += w * info_sum;
        weighted += w * weighted_sum;
    }
    out.prior.utc_minus_ap_ns = weighted / info;
    out.prior.sigma_ns = std::sqrt(1.0 / info);
    return out;
}

}  // namespace seampos::engine
