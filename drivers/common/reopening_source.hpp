// The skeleton every device source shares: open on the first wake-up, report a
// failed open as Lost once per outage and retry it with backoff, report a device
// that goes away as Lost and retry it after the minimum backoff, and report the
// first open as Opened and every later one as Recovered (the policy itself is
// Reconnect, reconnect.hpp). A driver says how to open, close and check its
// device and what it does while the device is open; this class decides when.
#pragma once

#include <optional>
#include <string>
#include <utility>

#include "drivers/common/reconnect.hpp"
#include "hal/source.hpp"

namespace seampos::drivers {

class ReopeningSource : public hal::Source {
public:
    // Closed: the retry deadline. Open: open_wake_at().
    std::optional<hal::MonoTime> wake_at() const final;
    // Closed: an open attempt when the retry is due. Open: on_open_wake().
    void on_wake(hal::MonoTime now) final;
    virtual bool is_open() const = 0;

protected:
    // What an open attempt came to: the detail of the Opened/Recovered event, or
    // the reason carried by the Lost event.
    struct OpenResult {
        bool opened = false;
        std::string text;
        static OpenResult ok(std::string detail) { return {true, std::move(detail)}; }
        static OpenResult failed(std::string why) { return {false, std::move(why)}; }
    };

    // Does no I/O: the first open attempt is due at once.
    ReopeningSource(BackoffOptions backoff, hal::MeasurementSink& sink)
        : sink_(sink), reconnect_(backoff) {}

    // Opens the device. After a failure the base calls close_device(), so a
    // half-opened device needs no cleanup here.
    virtual OpenResult open_device(hal::MonoTime now) = 0;
    // Releases whatever is open; harmless when nothing is. Destructors call it too.
    virtual void close_device() = 0;
    // After the Opened/Recovered event has been emitted.
    virtual void on_opened(hal::MonoTime) {}
    // While the device is open: the next wake-up wanted, and the work then.
    virtual std::optional<hal::MonoTime> open_wake_at() const { return std::nullopt; }
    virtual void on_open_wake(hal::MonoTime) {}

    // The open device went away: closes it, reports Lost with `why`, retries after min.
    void lose(hal::MonoTime now, const std::string& why);

    const Reconnect& reconnect() const { return reconnect_; }
    hal::MeasurementSink& sink() const { return sink_; }

private:
    void try_open(hal::MonoTime now);

    hal::MeasurementSink& sink_;
    Reconnect reconnect_;
};

}  // namespace seampos::drivers
