#include "drivers/pps/kernel_pps.hpp"

#include <fcntl.h>
#include <sys/timepps.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <limits>
#include <stdexcept>

#include "drivers/pps/pps_csv.hpp"

namespace seampos::drivers::pps {

// ---- pure parts ----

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

std::int64_t realtime_minus_mono_ns(const ClockSample& s) {
    // Halve the spread before adding, so two large monotonic values cannot overflow.
    const std::int64_t mono_mid = s.mono_before_ns + s.spread_ns() / 2;
    return s.realtime_ns - mono_mid;
}

std::int64_t realtime_to_mono_ns(std::int64_t t_realtime_ns, const ClockSample& s) {
    return t_realtime_ns - realtime_minus_mono_ns(s);
}

bool plausible_edge(std::int64_t t_edge_mono_ns, std::int64_t now_mono_ns) {
    const std::int64_t age = now_mono_ns - t_edge_mono_ns;
    return age >= -kPpsMaxEdgeLead.count() && age <= kPpsMaxEdgeAge.count();
}

SequenceTracker::Step SequenceTracker::observe(std::uint64_t sequence) {
    if (!last_) {
        last_ = sequence;
        return Step::First;
    }
    const std::uint64_t last = *last_;
    last_ = sequence;
    if (sequence == last) return Step::Repeat;
    if (sequence < last) {
        ++restarts_;
        return Step::Restart;
    }
    if (sequence == last + 1) return Step::Next;
    missed_ += sequence - last - 1;
    return Step::Gap;
}

// ---- the device source ----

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

KernelPpsSource::KernelPpsSource(KernelPpsOptions options, hal::MeasurementSink& sink,
                                 hal::RawTap* tap)
    : options_(std::move(options)), sink_(sink), tap_(tap), reconnect_(options_.backoff) {
    if (options_.path.empty()) throw std::invalid_argument("pps-kernel: the device path is empty");
    if (options_.poll_interval <= hal::Duration::zero()) options_.poll_interval = 100ms;
}

KernelPpsSource::~KernelPpsSource() { close_device(); }

std::string KernelPpsSource::name() const { return "pps-kernel:" + options_.device; }

void KernelPpsSource::close_device() {
    // On Linux the handle is the fd itself and time_pps_destroy closes it.
    if (handle_ >= 0) {
        ::time_pps_destroy(handle_);
    } else if (fd_ >= 0) {
        ::close(fd_);
    }
    handle_ = -1;
    fd_ = -1;
}

void KernelPpsSource::fail_open(hal::MonoTime now, const std::string& why) {
    close_device();
    if (reconnect_.on_failure(now)) {
        sink_.on_measurement(hal::SourceEvent{name(), now, hal::SourceEvent::Kind::Lost, why});
    }
}

void KernelPpsSource::try_open(hal::MonoTime now) {
    const char* path = options_.path.c_str();
    // Setting the capture mode needs write access; a read-only open still fetches
    // edges if the device already captures asserts (the kernel default).
    bool writable = true;
    fd_ = ::open(path, O_RDWR | O_CLOEXEC);
    if (fd_ < 0 && (errno == EACCES || errno == EPERM || errno == EROFS)) {
        writable = false;
        fd_ = ::open(path, O_RDONLY | O_CLOEXEC);
    }
    if (fd_ < 0) return fail_open(now, options_.path + ": " + std::strerror(errno));
    pps_handle_t h = -1;
    if (::time_pps_create(fd_, &h) != 0) {
        return fail_open(now, options_.path + ": not a PPS device (time_pps_create: " +
                                  std::strerror(errno) + ")");
    }
    handle_ = h;
    pps_params_t params{};
    if (::time_pps_getparams(handle_, &params) != 0) {
        return fail_open(now, options_.path + ": time_pps_getparams: " + std::strerror(errno));
    }
    if (writable) {
        params.mode |= PPS_CAPTUREASSERT | PPS_TSFMT_TSPEC;
        if (::time_pps_setparams(handle_, &params) != 0) {
            return fail_open(now, options_.path + ": time_pps_setparams(PPS_CAPTUREASSERT): " +
                                      std::strerror(errno));
        }
    } else if ((params.mode & PPS_CAPTUREASSERT) == 0) {
        return fail_open(now, options_.path + ": read-only and not capturing assert edges");
    }
    sequence_.reset();
    next_poll_at_ = now;  // fetch at once, to learn the current sequence
    sink_.on_measurement(hal::SourceEvent{name(), now, reconnect_.on_success(), options_.path});
}

void KernelPpsSource::lose(hal::MonoTime now, const std::string& why) {
    close_device();
    reconnect_.on_lost(now);
    sink_.on_measurement(hal::SourceEvent{name(), now, hal::SourceEvent::Kind::Lost,
                                          options_.path + ": " + why});
}

void KernelPpsSource::poll_once(hal::MonoTime now) {
    next_poll_at_ = now + options_.poll_interval;
    pps_info_t info{};
    const timespec zero{0, 0};  // return the latest capture at once, never block the loop
    if (::time_pps_fetch(handle_, PPS_TSFMT_TSPEC, &info, &zero) != 0) {
        if (errno == EINTR || errno == ETIMEDOUT) return;
        ++fetch_errors_;
        return lose(now, std::string("time_pps_fetch: ") + std::strerror(errno));
    }
    const ClockSample clocks = sample_clock_pair();
    const auto sequence = static_cast<std::uint64_t>(info.assert_sequence);
    if (sequence == 0) return;  // no edge captured since the device appeared
    const auto step = sequence_.observe(sequence);
    if (step == SequenceTracker::Step::Repeat) return;
    const auto t_real = timespec_to_ns(info.assert_timestamp);
    if (!t_real) {
        ++stale_edges_;
        return;
    }
    const std::int64_t t_mono = realtime_to_mono_ns(*t_real, clocks);
    if (!plausible_edge(t_mono, clocks.mono_after_ns)) {
        ++stale_edges_;
        return;
    }
    emit(t_mono, sequence, now);
}

void KernelPpsSource::emit(std::int64_t t_mono_ns, std::uint64_t sequence, hal::MonoTime now) {
    hal::PpsEdge edge{options_.device, hal::mono_from_ns(t_mono_ns), sequence};
    ++edges_;
    if (tap_ != nullptr) {
        const std::string row = format_pps_row(edge);
        tap_->on_raw(options_.device, kPpsCsvStream, now, row);
    }
    sink_.on_measurement(std::move(edge));
}

std::optional<hal::MonoTime> KernelPpsSource::wake_at() const {
    if (handle_ < 0) return reconnect_.retry_at();
    return next_poll_at_;
}

void KernelPpsSource::on_wake(hal::MonoTime now) {
    if (handle_ < 0) {
        if (reconnect_.retry_due(now)) try_open(now);
        return;
    }
    if (now >= next_poll_at_) poll_once(now);
}

hal::Counters KernelPpsSource::counters() const {
    return {{"opens", reconnect_.successes()},
            {"open_failures", reconnect_.failures()},
            {"losses", reconnect_.losses()},
            {"edges", edges_},
            {"missed_edges", sequence_.missed()},
            {"sequence_restarts", sequence_.restarts()},
            {"stale_edges", stale_edges_},
            {"fetch_errors", fetch_errors_}};
}

const std::array<std::string_view, 1> kKernelPpsOptionKeys{"path"};

std::unique_ptr<hal::Source> make_kernel_pps_source(const DriverSpec& spec,
                                                    hal::MeasurementSink& sink, hal::RawTap* tap) {
    KernelPpsOptions o;
    // Unknown keys are refused by drivers::make_source against kKernelPpsOptionKeys.
    auto path = spec.options.find("path");
    if (path == spec.options.end() || path->second.empty()) {
        throw DriverOptionError("path", "driver pps-kernel: \"path\" is required (e.g. /dev/pps0)");
    }
    o.path = path->second;
    if (!spec.device.empty()) o.device = spec.device;
    return std::make_unique<KernelPpsSource>(std::move(o), sink, tap);
}

}  // namespace seampos::drivers::pps
