#include "drivers/common/clock_pair.hpp"

#include <array>
#include <limits>

#include "hal/time.hpp"

namespace seampos::drivers {

std::optional<std::int64_t> timespec_to_ns(const timespec& ts) {
    if (ts.tv_nsec < 0 || ts.tv_nsec >= hal::kNsPerSecond) return std::nullopt;
    const auto sec = static_cast<std::int64_t>(ts.tv_sec);
    constexpr std::int64_t kMaxSec = std::numeric_limits<std::int64_t>::max() / hal::kNsPerSecond - 1;
    if (sec > kMaxSec || sec < -kMaxSec) return std::nullopt;
    return sec * hal::kNsPerSecond + static_cast<std::int64_t>(ts.tv_nsec);
}

std::optional<ClockSample> tightest_sample(std::span<const ClockSample> samples) {
    std::optional<ClockSample> best;
    for (const auto& s : samples) {
        if (s.spread_ns() < 0) continue;
        if (!best || s.spread_ns() < best->spread_ns()) best = s;
    }
    return best;
}

ClockSample sample_clock_pair() {
    std::array<ClockSample, 3> tries{};
    for (auto& s : tries) {
        timespec a{}, r{}, b{};
        ::clock_gettime(CLOCK_MONOTONIC, &a);
        ::clock_gettime(CLOCK_REALTIME, &r);
        ::clock_gettime(CLOCK_MONOTONIC, &b);
        s = {timespec_to_ns(a).value_or(0), timespec_to_ns(r).value_or(0), timespec_to_ns(b).value_or(0)};
    }
    return tightest_sample(tries).value_or(tries[0]);
}

std::int64_t realtime_minus_mono_ns(const ClockSample& s) {
    // Halve the spread before adding, so two large monotonic values cannot overflow.
    const std::int64_t mono_mid = s.mono_before_ns + s.spread_ns() / 2;
    return s.realtime_ns - mono_mid;
}

std::int64_t realtime_to_mono_ns(std::int64_t t_realtime_ns, const ClockSample& s) {
    return t_realtime_ns - realtime_minus_mono_ns(s);
}

}  // namespace seampos::drivers
