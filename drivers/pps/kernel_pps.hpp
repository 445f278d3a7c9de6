// Kernel PPS (RFC 2783, /dev/ppsN, through <sys/timepps.h> from pps-tools).
//
// Clock domains: the kernel stamps PPS edges with CLOCK_REALTIME. The engine is
// monotonic-only, so each edge is mapped to CLOCK_MONOTONIC with the offset
// between the two clocks, sampled right after the fetch as a (mono, real, mono)
// triple; the tightest of a few triples bounds the sampling error to its
// mono spread (well under a microsecond here). A step of CLOCK_REALTIME between
// the edge and the sample would misplace the edge, so an edge that maps outside
// [now - kPpsMaxEdgeAge, now] is dropped and counted, never emitted.
//
// The Linux PPS device has no useful poll() (it always reports readable), so
// the source is timer-driven: it fetches with a zero timeout (the kernel then
// returns the latest captured edge at once) every poll interval and emits the
// edge when the assert sequence advances. The kernel's own timestamp makes the
// poll latency irrelevant to the edge's time.
#pragma once

#include <time.h>

#include <array>
#include <chrono>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>

#include "drivers/common/reconnect.hpp"
#include "drivers/registry.hpp"
#include "hal/source.hpp"

namespace seampos::drivers::pps {

using namespace std::chrono_literals;

// ---- pure parts (unit-tested without hardware) ----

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

// Reads the clocks now: the tightest of three (mono, real, mono) triples. Shared by
// every source that maps a CLOCK_REALTIME kernel stamp onto CLOCK_MONOTONIC.
ClockSample sample_clock_pair();

// realtime - monotonic at the sample (the realtime reading sits mid-way between the two).
std::int64_t realtime_minus_mono_ns(const ClockSample& s);

// A CLOCK_REALTIME instant on CLOCK_MONOTONIC through the sampled offset.
std::int64_t realtime_to_mono_ns(std::int64_t t_realtime_ns, const ClockSample& s);

// Edges older than this at the time they are read are stale (an edge held by
// the kernel from before we opened the device, or a realtime step).
inline constexpr hal::Duration kPpsMaxEdgeAge = 2s;
// The sampling may put a fresh edge this far in the future; more is a clock step.
inline constexpr hal::Duration kPpsMaxEdgeLead = 1ms;

bool plausible_edge(std::int64_t t_edge_mono_ns, std::int64_t now_mono_ns);

// Follows a PPS sequence number: new edges, repeats (no edge since the last
// fetch), gaps (edges missed) and restarts (the counter went backwards: the
// device was re-created).
class SequenceTracker {
public:
    enum class Step : std::uint8_t { First, Next, Repeat, Gap, Restart };
    Step observe(std::uint64_t sequence);
    std::uint64_t missed() const { return missed_; }  // edges skipped in gaps, total
    std::uint64_t restarts() const { return restarts_; }
    void reset() { last_.reset(); }

private:
    std::optional<std::uint64_t> last_;
    std::uint64_t missed_ = 0;
    std::uint64_t restarts_ = 0;
};

// ---- the device source ----

struct KernelPpsOptions {
    std::string path;  // /dev/pps0
    std::string device = "pps0";
    hal::Duration poll_interval = 100ms;
    BackoffOptions backoff;
};

class KernelPpsSource final : public hal::Source {
public:
    // Does no I/O: the first on_wake() (due at once) opens the device.
    KernelPpsSource(KernelPpsOptions options, hal::MeasurementSink& sink, hal::RawTap* tap);
    ~KernelPpsSource() override;
    KernelPpsSource(const KernelPpsSource&) = delete;
    KernelPpsSource& operator=(const KernelPpsSource&) = delete;

    std::string name() const override;
    int fd() const override { return -1; }  // timer-driven, see above
    void on_readable(hal::MonoTime) override {}
    std::optional<hal::MonoTime> wake_at() const override;
    void on_wake(hal::MonoTime now) override;
    hal::Counters counters() const override;

private:
    void try_open(hal::MonoTime now);
    void fail_open(hal::MonoTime now, const std::string& why);
    void lose(hal::MonoTime now, const std::string& why);
    void close_device();
    void poll_once(hal::MonoTime now);
    void emit(std::int64_t t_mono_ns, std::uint64_t sequence, hal::MonoTime now);

    KernelPpsOptions options_;
    hal::MeasurementSink& sink_;
    hal::RawTap* tap_;
    int fd_ = -1;
    int handle_ = -1;  // pps_handle_t (an int on Linux)
    Reconnect reconnect_;  // while the device is closed
    hal::MonoTime next_poll_at_{};  // while it is open
    SequenceTracker sequence_;
    std::uint64_t edges_ = 0;
    std::uint64_t stale_edges_ = 0;
    std::uint64_t fetch_errors_ = 0;
};

// Registry entry: driver "pps-kernel", option path (required, e.g. /dev/pps0).
extern const std::array<std::string_view, 1> kKernelPpsOptionKeys;
std::unique_ptr<hal::Source> make_kernel_pps_source(const DriverSpec& spec,
                                                    hal::MeasurementSink& sink, hal::RawTap* tap);

}  // namespace seampos::drivers::pps
