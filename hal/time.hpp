// Strong time types. Every timestamp is int64 nanoseconds tagged with the
// clock it was read from, so a device-monotonic time can never be mixed with a
// GNSS/UTC time (or an AP's TSF) without an explicit, reviewed conversion.
#pragma once

#include <chrono>
#include <cstdint>

namespace seampos::hal {

enum class ClockDomain : std::uint8_t {
    DeviceMonotonic,  // CLOCK_MONOTONIC of the device that took the measurement
    Utc,              // UTC as given by GNSS (ns since 1970-01-01, POSIX: no leap seconds counted)
    ApTsf,            // an access point's TSF clock
    Bluetooth,        // a Bluetooth controller's native clock
};

// A clock tag usable with std::chrono::time_point. It has no now(): hal does no I/O.
template <ClockDomain D>
struct TaggedClock {
    using rep = std::int64_t;
    using period = std::nano;
    using duration = std::chrono::nanoseconds;
    using time_point = std::chrono::time_point<TaggedClock>;
    static constexpr bool is_steady = D == ClockDomain::DeviceMonotonic;
    static constexpr ClockDomain domain = D;
};

using MonoClock = TaggedClock<ClockDomain::DeviceMonotonic>;
using UtcClock = TaggedClock<ClockDomain::Utc>;
// One AP's clock, in ns: the seampos vendor IE's transmit time, or the beacon's
// 1 µs TSF field scaled. Each AP has its own epoch (its power-up) and rate, so
// two APs' times compare only through a sync filter's offset to UTC.
using ApTsfClock = TaggedClock<ClockDomain::ApTsf>;
// A Bluetooth controller's native clock (CLKN), in ns. The controller counts
// half-slots of kBtClockTickNs; each controller has its own epoch.
using BtClock = TaggedClock<ClockDomain::Bluetooth>;

using Duration = std::chrono::nanoseconds;
using MonoTime = MonoClock::time_point;
using UtcTime = UtcClock::time_point;
using ApTsfTime = ApTsfClock::time_point;
using BtTime = BtClock::time_point;

template <class Clock>
constexpr std::int64_t to_ns(std::chrono::time_point<Clock> t) {
    return t.time_since_epoch().count();
}
constexpr MonoTime mono_from_ns(std::int64_t ns) { return MonoTime{Duration{ns}}; }
constexpr UtcTime utc_from_ns(std::int64_t ns) { return UtcTime{Duration{ns}}; }
constexpr ApTsfTime ap_tsf_from_ns(std::int64_t ns) { return ApTsfTime{Duration{ns}}; }
constexpr BtTime bt_from_ns(std::int64_t ns) { return BtTime{Duration{ns}}; }

// CLKN ticks at 3.2 kHz: one tick is half a 625 µs slot.
inline constexpr std::int64_t kBtClockTickNs = 312'500;
constexpr BtTime bt_from_ticks(std::uint32_t clkn) { return bt_from_ns(static_cast<std::int64_t>(clkn) * kBtClockTickNs); }

inline constexpr std::int64_t kNsPerSecond = 1'000'000'000;

// A span of int64 nanoseconds as seconds, for arithmetic in filters and models.
constexpr double seconds_of(std::int64_t dt_ns) { return static_cast<double>(dt_ns) * 1e-9; }
// Seconds from from_ns to to_ns (negative when to_ns is earlier).
constexpr double seconds_between(std::int64_t from_ns, std::int64_t to_ns) { return seconds_of(to_ns - from_ns); }
// The same for typed spans and time points: the integer nanoseconds are taken
// first, so the double is exactly the one of the int64 forms. Two time points
// must share a clock: seconds between a MonoTime and a UtcTime do not compile.
constexpr double seconds_of(Duration dt) { return seconds_of(dt.count()); }
template <class Clock>
constexpr double seconds_between(std::chrono::time_point<Clock> from, std::chrono::time_point<Clock> to) {
    return seconds_between(to_ns(from), to_ns(to));
}

}  // namespace seampos::hal
