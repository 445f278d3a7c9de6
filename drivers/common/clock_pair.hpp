// Mapping a CLOCK_REALTIME kernel stamp (a PPS edge, a packet's receive time)
// onto CLOCK_MONOTONIC, the engine's only clock: the offset between the two is
// sampled as a (mono, real, mono) triple, and the tightest of a few triples
// bounds the sampling error to its monotonic spread (well under a microsecond).
// Shared by the PPS drivers and the WiFi monitor source.
#pragma once

#include <time.h>

#include <cstdint>
#include <optional>
#include <span>

namespace seampos::drivers {

// A timespec as ns; nothing for tv_nsec outside [0, 1e9) or a seconds value that overflows.
std::optional<std::int64_t> timespec_to_ns(const timespec& ts);

// CLOCK_MONOTONIC read just before and just after a CLOCK_REALTIME reading.
struct ClockSample {
    std::int64_t mono_before_ns = 0;
    std::int64_t realtime_ns = 0;
    std::int64_t mono_after_ns = 0;
    std::int64_t spread_ns() const { return mono_after_ns - mono_before_ns; }
};

// The sample with the smallest spread (the best bound on the offset); samples
// with a negative spread are impossible and skipped. Nothing if none is usable.
std::optional<ClockSample> tightest_sample(std::span<const ClockSample> samples);

// Reads the clocks now: the tightest of three (mono, real, mono) triples.
ClockSample sample_clock_pair();

// realtime - monotonic at the sample (the realtime reading sits mid-way between the two).
std::int64_t realtime_minus_mono_ns(const ClockSample& s);

// A CLOCK_REALTIME instant on CLOCK_MONOTONIC through the sampled offset.
std::int64_t realtime_to_mono_ns(std::int64_t t_realtime_ns, const ClockSample& s);

}  // namespace seampos::drivers
