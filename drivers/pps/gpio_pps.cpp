#include "drivers/pps/gpio_pps.hpp"

#include <gpiod.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <cstring>
#include <stdexcept>

#include "drivers/pps/pps_csv.hpp"

namespace seampos::drivers::pps {

namespace {

constexpr const char* kConsumer = "seamposd";
constexpr unsigned kEventsPerRead = 16;

}  // namespace

std::optional<std::int64_t> event_time_to_mono(std::int64_t t_event_ns, const ClockSample& clocks) {
    if (plausible_edge(t_event_ns, clocks.mono_after_ns)) return t_event_ns;
    // Realtime is decades ahead of monotonic, so the two windows never overlap.
    const std::int64_t as_mono = realtime_to_mono_ns(t_event_ns, clocks);
    if (plausible_edge(as_mono, clocks.mono_after_ns)) return as_mono;
    return std::nullopt;
}

GpioPpsSource::GpioPpsSource(GpioPpsOptions options, hal::MeasurementSink& sink, hal::RawTap* tap)
    : ReopeningSource(options.backoff, sink), options_(std::move(options)), tap_(tap) {
    if (options_.chip.empty()) throw std::invalid_argument("pps-gpio: the chip is empty");
}

GpioPpsSource::~GpioPpsSource() { close_device(); }

std::string GpioPpsSource::name() const { return "pps-gpio:" + options_.device; }

std::string GpioPpsSource::where() const {
    return "gpio " + options_.chip + " line " + std::to_string(options_.line);
}

void GpioPpsSource::close_device() {
    if (line_ != nullptr) ::gpiod_line_release(line_);
    if (chip_ != nullptr) ::gpiod_chip_close(chip_);  // also frees the line object
    line_ = nullptr;
    chip_ = nullptr;
    event_fd_ = -1;
}

ReopeningSource::OpenResult GpioPpsSource::open_device(hal::MonoTime) {
    chip_ = ::gpiod_chip_open_lookup(options_.chip.c_str());
    if (chip_ == nullptr) return OpenResult::failed(where() + ": cannot open chip: " + std::strerror(errno));
    line_ = ::gpiod_chip_get_line(chip_, options_.line);
    if (line_ == nullptr) return OpenResult::failed(where() + ": no such line: " + std::strerror(errno));
    if (::gpiod_line_request_rising_edge_events(line_, kConsumer) != 0) {
        return OpenResult::failed(where() + ": cannot request rising-edge events: " + std::strerror(errno));
    }
    event_fd_ = ::gpiod_line_event_get_fd(line_);
    if (event_fd_ < 0) return OpenResult::failed(where() + ": no event fd: " + std::strerror(errno));
    sequence_ = 0;
    return OpenResult::ok(where());
}

void GpioPpsSource::on_readable(hal::MonoTime now) {
    if (event_fd_ < 0) return;
    std::array<gpiod_line_event, kEventsPerRead> events{};
    const int n = ::gpiod_line_event_read_fd_multiple(event_fd_, events.data(), kEventsPerRead);
    if (n < 0) {
        if (errno == EAGAIN || errno == EINTR) return;
        return lose(now, where() + ": event read: " + std::strerror(errno));
    }
    const ClockSample clocks = sample_clock_pair();
    for (int i = 0; i < n; ++i) {
        const auto& ev = events[static_cast<std::size_t>(i)];
        if (ev.event_type != GPIOD_LINE_EVENT_RISING_EDGE) continue;
        const auto t_ns = timespec_to_ns(ev.ts);
        const auto t_mono = t_ns ? event_time_to_mono(*t_ns, clocks) : std::nullopt;
        if (!t_mono) {
            ++stale_edges_;
            continue;
        }
        if (*t_mono != *t_ns) ++realtime_stamps_;
        hal::PpsEdge edge{options_.device, hal::mono_from_ns(*t_mono), ++sequence_};
        ++edges_;
        if (tap_ != nullptr) tap_->on_raw(options_.device, kPpsCsvStream, now, format_pps_row(edge));
        sink().on_measurement(std::move(edge));
    }
}

hal::Counters GpioPpsSource::counters() const {
    return {{"opens", reconnect().successes(), "the device was opened (the first time and after each loss)"},
            {"open_failures", reconnect().failures(), "an open failed; retried with backoff"},
            {"losses", reconnect().losses(),
             "an open device went away (read error, hang-up, removal); reopened with backoff"},
            {"edges", edges_, "PPS edges emitted"},
            {"realtime_stamps", realtime_stamps_,
             "edges the kernel stamped with CLOCK_REALTIME, converted to monotonic"},
            {"stale_edges", stale_edges_, "edges older than the last one emitted, dropped"}};
}

const std::array<std::string_view, 2> kGpioPpsOptionKeys{"chip", "line"};

std::unique_ptr<hal::Source> make_gpio_pps_source(const DriverSpec& spec,
                                                  hal::MeasurementSink& sink, hal::RawTap* tap) {
    // Unknown keys are refused by drivers::make_source against kGpioPpsOptionKeys.
    GpioPpsOptions o;
    auto chip = spec.options.find("chip");
    if (chip == spec.options.end() || chip->second.empty()) {
        throw DriverOptionError("chip", "driver pps-gpio: \"chip\" is required (e.g. gpiochip0)");
    }
    o.chip = chip->second;
    auto line = spec.options.find("line");
    if (line == spec.options.end()) {
        throw DriverOptionError("line", "driver pps-gpio: \"line\" is required (the line offset, e.g. 18)");
    }
    const std::string& v = line->second;
    const auto r = std::from_chars(v.data(), v.data() + v.size(), o.line);
    if (v.empty() || r.ec != std::errc{} || r.ptr != v.data() + v.size()) {
        throw DriverOptionError("line", "driver pps-gpio: line \"" + v + "\" is not a line offset");
    }
    if (!spec.device.empty()) o.device = spec.device;
    return std::make_unique<GpioPpsSource>(std::move(o), sink, tap);
}

}  // namespace seampos::drivers::pps
