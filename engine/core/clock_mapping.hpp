// What the time module hands every other module: a snapshot of one device's
// monotonic → UTC mapping with its uncertainty (engine/time/clock_mapper.hpp
// makes it). Modules that time-stamp measurements in UTC read only this.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <optional>

#include "engine/estimation/clock_model.hpp"
#include "hal/time.hpp"

namespace seampos::engine {

enum class TimeQuality : std::uint8_t { Nmea, Pps };
const char* to_string(TimeQuality q);

// A whole-second step of the UTC labels (leap second, or a receiver's time
// correction), applied from the edge at t_mono on.
struct TimeStep {
    hal::MonoTime t_mono;
    std::int64_t step_ns = 0;  // +1e9: UTC skipped a second; -1e9: UTC repeated one
};

struct MappedTime {
    hal::UtcTime t_utc;
    double sigma_ns = 0.0;  // 1σ
};

// A snapshot of the mapping: utc(t) = t + offset_ns + frac_ns + rate_ppb·(t − t_ref)[s].
struct ClockMapping {
    TimeQuality quality = TimeQuality::Nmea;
    hal::MonoTime t_ref;          // the mapper's latest event ("now")
    std::int64_t offset_ns = 0;   // UTC − monotonic at t_ref, whole nanoseconds
    double frac_ns = 0.0;         // sub-nanosecond remainder of the offset, in [-0.5, 0.5]
    double rate_ppb = 0.0;        // UTC runs (1 + rate_ppb·1e-9) ns per monotonic ns
    double sigma_ns = 0.0;        // 1σ of to_utc(t_ref)
    double sigma_rate_ppb = 0.0;
    Eigen::Matrix2d cov_ns_ppb = Eigen::Matrix2d::Zero();  // [ns², ns·ppb; ns·ppb, ppb²]
    double bias_sigma_ns = 0.0;   // constant NMEA latency uncertainty (NMEA quality only)
    ClockNoise noise;             // to grow the uncertainty when extrapolating
    std::optional<TimeStep> last_step;

    // Before last_step, times map on the UTC labels that were in force then.
    hal::UtcTime to_utc(hal::MonoTime t) const;
    double sigma_at_ns(hal::MonoTime t) const;  // grows with |t − t_ref|
    MappedTime map(hal::MonoTime t) const { return {to_utc(t), sigma_at_ns(t)}; }
};

}  // namespace seampos::engine
