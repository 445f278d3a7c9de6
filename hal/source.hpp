// The source interface: a pollable fd plus timers. A source reads raw bytes,
// hands them (once framed) to the recorder tap, decodes them with its driver's
// pure functions and emits measurements to a sink. The event loop owns no
// driver knowledge; it only watches fd() and wake_at().
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "hal/counter_list.hpp"
#include "hal/measurement.hpp"
#include "hal/time.hpp"

namespace seampos::hal {

class MeasurementSink {
public:
    virtual ~MeasurementSink() = default;
    virtual void on_measurement(const Measurement& m) = 0;
};

// Receives raw driver input exactly as read (after framing), for the recorder.
// stream names the recording file it belongs to, e.g. "gnss.nmea".
class RawTap {
public:
    virtual ~RawTap() = default;
    virtual void on_raw(std::string_view device, std::string_view stream, MonoTime t_rx,
                        std::span<const char> bytes) = 0;
};

// A source's counters as it lists them itself (name, value, one-line meaning):
// STATUS shows each under its name, so a counter a driver adds reaches clients
// without the daemon naming it.
using Counters = CounterList;

class Source {
public:
    virtual ~Source() = default;
    virtual std::string name() const = 0;
    // The fd to poll for readability, or -1 (closed, waiting to reopen, timer-driven).
    // The loop re-reads it after every call into the source.
    virtual int fd() const = 0;
    virtual void on_readable(MonoTime now) = 0;
    // Next deadline on the device monotonic clock, if the source wants a wake-up.
    virtual std::optional<MonoTime> wake_at() const = 0;
    virtual void on_wake(MonoTime now) = 0;
    // A finite source (a replay) returns true once it has emitted everything.
    virtual bool finished() const { return false; }
    virtual Counters counters() const = 0;
};

}  // namespace seampos::hal
