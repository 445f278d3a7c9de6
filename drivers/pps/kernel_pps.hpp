// Kernel PPS (RFC 2783, /dev/ppsN, through <sys/timepps.h> from pps-tools).
//
// Clock domains: the kernel stamps PPS edges with CLOCK_REALTIME. The engine is
// monotonic-only, so each edge is mapped to CLOCK_MONOTONIC with the clock-pair
// sample taken right after the fetch (drivers/common/clock_pair.hpp). A step of CLOCK_REALTIME between
// the edge and the sample would misplace the edge, so an edge that maps outside
// [now - kPpsMaxEdgeAge, now] is dropped and counted, never emitted.
//
// The Linux PPS device has no useful poll() (it always reports readable), so
// the source is timer-driven: it fetches with a zero timeout (the kernel then
// returns the latest captured edge at once) every poll interval and emits the
// edge when the assert sequence advances. The kernel's own timestamp makes the
// poll latency irrelevant to the edge's time.
#pragma once

#include <array>
#include <chrono>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include "drivers/common/clock_pair.hpp"
#include "drivers/common/reconnect.hpp"
#include "drivers/common/reopening_source.hpp"
#include "drivers/common/unique_fd.hpp"
#include "drivers/registry.hpp"
#include "hal/source.hpp"

namespace seampos::drivers::pps {

using namespace std::chrono_literals;

// ---- pure parts (unit-tested without hardware) ----

// The clock-pair sampling lives in drivers/common (the WiFi monitor source uses
// it too); these names keep it reachable as part of the PPS driver's pure parts.
using drivers::ClockSample;
using drivers::realtime_minus_mono_ns;
using drivers::realtime_to_mono_ns;
using drivers::sample_clock_pair;
using drivers::tightest_sample;
using drivers::timespec_to_ns;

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

class KernelPpsSource final : public ReopeningSource {
public:
    // Does no I/O: the first on_wake() (due at once) opens the device.
    KernelPpsSource(KernelPpsOptions options, hal::MeasurementSink& sink, hal::RawTap* tap);
    ~KernelPpsSource() override;
    KernelPpsSource(const KernelPpsSource&) = delete;
    KernelPpsSource& operator=(const KernelPpsSource&) = delete;

    std::string name() const override;
    int fd() const override { return -1; }  // timer-driven, see above
    void on_readable(hal::MonoTime) override {}
    hal::Counters counters() const override;
    bool is_open() const override { return handle_ >= 0; }

private:
    OpenResult open_device(hal::MonoTime now) override;
    void close_device() override;
    std::optional<hal::MonoTime> open_wake_at() const override { return next_poll_at_; }
    void on_open_wake(hal::MonoTime now) override;
    void poll_once(hal::MonoTime now);
    void emit(std::int64_t t_mono_ns, std::uint64_t sequence, hal::MonoTime now);

    KernelPpsOptions options_;
    hal::RawTap* tap_;
    UniqueFd fd_;
    int handle_ = -1;  // pps_handle_t (an int on Linux): the same fd, once time_pps_create took it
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
