// The reconnect policy every device driver shares: a device that cannot be opened
// (or that goes away) is reported Lost once per outage, not once per retry, and
// retried with exponential backoff; the first open after an outage is reported
// Recovered, the very first open Opened. Pure state: the driver does the I/O and
// emits the events this class says are due, so the policy is tested on its own.
#pragma once

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <optional>

#include "hal/measurement.hpp"
#include "hal/time.hpp"

namespace seampos::drivers {

using namespace std::chrono_literals;

// The delay before the first retry (`min`) doubles after each further failure up to `max`.
struct BackoffOptions {
    hal::Duration min = 250ms;
    hal::Duration max = 8s;

    // A zero or negative min would retry in a busy loop, so it falls back to the
    // default; a max below min is raised to min.
    BackoffOptions sanitized() const {
        BackoffOptions out = *this;
        if (out.min <= hal::Duration::zero()) out.min = BackoffOptions{}.min;
        out.max = std::max(out.max, out.min);
        return out;
    }
};

class Reconnect {
public:
    // The first attempt is due at once (retry_at() is the epoch), so a source does
    // no I/O in its constructor and opens on its first wake-up.
    explicit Reconnect(BackoffOptions options)
        : options_(options.sanitized()), backoff_(options_.min) {}

    // An attempt to open failed. Schedules the next one after the current backoff,
    // then doubles it. True when a Lost event is due: the first failure of an outage.
    [[nodiscard]] bool on_failure(hal::MonoTime now) {
        ++failures_;
        const bool lost_due = !in_outage_;
        in_outage_ = true;
        schedule_retry(now);
        return lost_due;
    }

    // A device that was open went away. A Lost event is always due (the device was
    // up); the first retry comes after the minimum backoff, as a fresh outage.
    void on_lost(hal::MonoTime now) {
        ++losses_;
        in_outage_ = true;
        backoff_ = options_.min;
        schedule_retry(now);
    }

    // An attempt succeeded: no retry is pending and the backoff starts again from
    // min. Returns the event that is due: Opened the first time, else Recovered.
    [[nodiscard]] hal::SourceEvent::Kind on_success() {
        const bool first = successes_ == 0 && !in_outage_;
        ++successes_;
        in_outage_ = false;
        retry_at_.reset();
        backoff_ = options_.min;
        return first ? hal::SourceEvent::Kind::Opened : hal::SourceEvent::Kind::Recovered;
    }

    // When the next attempt is due; nothing while the device is open.
    std::optional<hal::MonoTime> retry_at() const { return retry_at_; }
    bool retry_due(hal::MonoTime now) const { return retry_at_ && now >= *retry_at_; }
    // The delay the next failure will schedule.
    hal::Duration next_backoff() const { return backoff_; }
    // A Lost was reported and no Recovered yet.
    bool in_outage() const { return in_outage_; }
    const BackoffOptions& options() const { return options_; }

    std::uint64_t successes() const { return successes_; }  // opens (connects)
    std::uint64_t failures() const { return failures_; }    // failed attempts
    std::uint64_t losses() const { return losses_; }        // open devices that went away

private:
    void schedule_retry(hal::MonoTime now) {
        // Saturates rather than overflowing the clock for an enormous max.
        const bool saturate = now.time_since_epoch() > hal::Duration::zero() &&
                              backoff_ > hal::MonoTime::max() - now;
        retry_at_ = saturate ? hal::MonoTime::max() : now + backoff_;
        // Halving max instead of doubling backoff_ cannot overflow for any max.
        backoff_ = backoff_ > options_.max / 2 ? options_.max : backoff_ * 2;
    }

    BackoffOptions options_;
    hal::Duration backoff_;
    std::optional<hal::MonoTime> retry_at_ = hal::MonoTime{};
    bool in_outage_ = false;
    std::uint64_t successes_ = 0;
    std::uint64_t failures_ = 0;
    std::uint64_t losses_ = 0;
};

}  // namespace seampos::drivers
