// PPS on a GPIO line through libgpiod 1.6 (character device /dev/gpiochipN):
// rising-edge events, read from the line's event fd when the loop sees it
// readable. The edge is time-stamped by the kernel in its interrupt handler.
//
// Clock domain: since Linux 5.7 the GPIO character device stamps events with
// CLOCK_MONOTONIC (before that, CLOCK_REALTIME). The source tells the two apart
// per event by which clock the stamp is close to (event_time_to_mono), so it is
// right on either kernel; on >= 5.7 no conversion happens. The GPIO uAPI v1
// that libgpiod 1.6 uses carries no sequence number, so the source numbers the
// edges itself from 1 (restarting at 1 after a reopen).
#pragma once

#include <array>
#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>

#include "drivers/pps/kernel_pps.hpp"
#include "drivers/common/reconnect.hpp"
#include "drivers/common/reopening_source.hpp"
#include "drivers/registry.hpp"
#include "hal/source.hpp"

struct gpiod_chip;
struct gpiod_line;

namespace seampos::drivers::pps {

// A GPIO event stamp (ns) on CLOCK_MONOTONIC: taken as monotonic if it lies
// within the plausible edge window of the monotonic clock, converted through the
// sample if it lies within that window of the realtime clock, else nothing.
std::optional<std::int64_t> event_time_to_mono(std::int64_t t_event_ns, const ClockSample& clocks);

struct GpioPpsOptions {
    std::string chip;       // gpiochip0, /dev/gpiochip0, a label or a number
    unsigned line = 0;      // line offset on the chip
    std::string device = "pps0";
    BackoffOptions backoff;
};

class GpioPpsSource final : public ReopeningSource {
public:
    // Does no I/O: the first on_wake() (due at once) requests the line.
    GpioPpsSource(GpioPpsOptions options, hal::MeasurementSink& sink, hal::RawTap* tap);
    ~GpioPpsSource() override;
    GpioPpsSource(const GpioPpsSource&) = delete;
    GpioPpsSource& operator=(const GpioPpsSource&) = delete;

    std::string name() const override;
    int fd() const override { return event_fd_; }
    void on_readable(hal::MonoTime now) override;
    hal::Counters counters() const override;
    bool is_open() const override { return event_fd_ >= 0; }

private:
    OpenResult open_device(hal::MonoTime now) override;
    // Releases the line and closes the chip (libgpiod owns the event fd).
    void close_device() override;
    std::string where() const;

    GpioPpsOptions options_;
    hal::RawTap* tap_;
    gpiod_chip* chip_ = nullptr;
    gpiod_line* line_ = nullptr;
    int event_fd_ = -1;
    std::uint64_t sequence_ = 0;
    std::uint64_t edges_ = 0;
    std::uint64_t realtime_stamps_ = 0;  // events stamped on CLOCK_REALTIME (kernel < 5.7)
    std::uint64_t stale_edges_ = 0;
};

// Registry entry: driver "pps-gpio", options chip (required) and line (required, an offset).
extern const std::array<std::string_view, 2> kGpioPpsOptionKeys;
std::unique_ptr<hal::Source> make_gpio_pps_source(const DriverSpec& spec,
                                                  hal::MeasurementSink& sink, hal::RawTap* tap);

}  // namespace seampos::drivers::pps
