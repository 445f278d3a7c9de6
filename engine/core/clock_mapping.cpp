#include "engine/core/clock_mapping.hpp"

#include <algorithm>
#include <cmath>

namespace seampos::engine {

const char* to_string(TimeQuality q) {
    switch (q) {
        case TimeQuality::Nmea: return "nmea";
        case TimeQuality::Pps: return "pps";
    }
    return "unknown";
}

hal::UtcTime ClockMapping::to_utc(hal::MonoTime t) const {
    const std::int64_t t_ns = hal::to_ns(t);
    const double corr_ns = frac_ns + rate_ppb * hal::seconds_of(t_ns - hal::to_ns(t_ref));
    std::int64_t utc_ns = t_ns + offset_ns + std::llround(corr_ns);
    if (last_step && t_ns < hal::to_ns(last_step->t_mono)) utc_ns -= last_step->step_ns;
    return hal::utc_from_ns(utc_ns);
}

double ClockMapping::sigma_at_ns(hal::MonoTime t) const {
    const double dt_s = hal::seconds_of(hal::to_ns(t) - hal::to_ns(t_ref));
    const Eigen::RowVector2d j{1.0, dt_s};
    const double var = (j * cov_ns_ppb * j.transpose())(0, 0) +
                       clock_model::process_noise(dt_s, noise)(0, 0) +
                       bias_sigma_ns * bias_sigma_ns;
    return std::sqrt(std::max(var, 0.0));
}

}  // namespace seampos::engine
