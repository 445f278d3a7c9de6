#include "drivers/pps/kernel_pps.hpp"

#include <fcntl.h>
#include <sys/timepps.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>

#include "drivers/pps/pps_csv.hpp"

namespace seampos::drivers::pps {

// ---- pure parts ----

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

KernelPpsSource::KernelPpsSource(KernelPpsOptions options, hal::MeasurementSink& sink,
                                 hal::RawTap* tap)
    : ReopeningSource(options.backoff, sink), options_(std::move(options)), tap_(tap) {
    if (options_.path.empty()) throw std::invalid_argument("pps-kernel: the device path is empty");
    if (options_.poll_interval <= hal::Duration::zero()) options_.poll_interval = 100ms;
}

KernelPpsSource::~KernelPpsSource() { close_device(); }

std::string KernelPpsSource::name() const { return "pps-kernel:" + options_.device; }

void KernelPpsSource::close_device() {
    // On Linux the handle is the fd itself and time_pps_destroy closes it.
    if (handle_ >= 0) {
        ::time_pps_destroy(handle_);
        (void)fd_.release();
    }
    fd_.reset();
    handle_ = -1;
}

ReopeningSource::OpenResult KernelPpsSource::open_device(hal::MonoTime now) {
    const char* path = options_.path.c_str();
    // Setting the capture mode needs write access; a read-only open still fetches
    // edges if the device already captures asserts (the kernel default).
    bool writable = true;
    fd_.reset(::open(path, O_RDWR | O_CLOEXEC));
    if (!fd_ && (errno == EACCES || errno == EPERM || errno == EROFS)) {
        writable = false;
        fd_.reset(::open(path, O_RDONLY | O_CLOEXEC));
    }
    if (!fd_) return OpenResult::failed(options_.path + ": " + std::strerror(errno));
    pps_handle_t h = -1;
    if (::time_pps_create(fd_.get(), &h) != 0) {
        return OpenResult::failed(options_.path + ": not a PPS device (time_pps_create: " +
                                  std::strerror(errno) + ")");
    }
    handle_ = h;
    pps_params_t params{};
    if (::time_pps_getparams(handle_, &params) != 0) {
        return OpenResult::failed(options_.path + ": time_pps_getparams: " + std::strerror(errno));
    }
    if (writable) {
        params.mode |= PPS_CAPTUREASSERT | PPS_TSFMT_TSPEC;
        if (::time_pps_setparams(handle_, &params) != 0) {
            return OpenResult::failed(options_.path + ": time_pps_setparams(PPS_CAPTUREASSERT): " +
                                      std::strerror(errno));
        }
    } else if ((params.mode & PPS_CAPTUREASSERT) == 0) {
        return OpenResult::failed(options_.path + ": read-only and not capturing assert edges");
    }
    sequence_.reset();
    next_poll_at_ = now;  // fetch at once, to learn the current sequence
    return OpenResult::ok(options_.path);
}

void KernelPpsSource::poll_once(hal::MonoTime now) {
    next_poll_at_ = now + options_.poll_interval;
    pps_info_t info{};
    const timespec zero{0, 0};  // return the latest capture at once, never block the loop
    if (::time_pps_fetch(handle_, PPS_TSFMT_TSPEC, &info, &zero) != 0) {
        if (errno == EINTR || errno == ETIMEDOUT) return;
        ++fetch_errors_;
        return lose(now, options_.path + ": time_pps_fetch: " + std::strerror(errno));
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
    sink().on_measurement(std::move(edge));
}

void KernelPpsSource::on_open_wake(hal::MonoTime now) {
    if (now >= next_poll_at_) poll_once(now);
}

hal::Counters KernelPpsSource::counters() const {
    return {{"opens", reconnect().successes(), "the device was opened (the first time and after each loss)"},
            {"open_failures", reconnect().failures(), "an open failed; retried with backoff"},
            {"losses", reconnect().losses(),
             "an open device went away (read error, hang-up, removal); reopened with backoff"},
            {"edges", edges_, "PPS edges emitted"},
            {"missed_edges", sequence_.missed(),
             "edges the kernel counted that were never fetched (sequence gaps)"},
            {"sequence_restarts", sequence_.restarts(),
             "the kernel PPS sequence number went backwards (device reset)"},
            {"stale_edges", stale_edges_, "edges older than the last one emitted, dropped"},
            {"fetch_errors", fetch_errors_, "PPS_FETCH ioctls that failed"}};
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
