// Fix-cycle assembly: decoded NMEA sentences -> one hal::GnssFix (and one
// hal::GnssSky when GSV/GSA were seen) per receiver epoch.
//
// An epoch is the run of sentences sharing one time of day; sentences without
// a time (GSA, GSV, VTG) join the epoch being assembled. The assembler learns
// which sentence ends the receiver's cycle (the last one seen before the time
// of day changed) and emits as soon as that sentence arrives; until it has
// learned, or when the cycle changes, it emits when a new time of day arrives,
// or on flush().
#pragma once

#include <chrono>
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "drivers/gnss/nmea.hpp"
#include "hal/measurement.hpp"
#include "hal/time.hpp"

namespace seampos::drivers::gnss {

struct EpochOptions {
    // Date for epochs before any RMC/ZDA date (gpsd logs: "# Date:" header).
    std::optional<std::chrono::year_month_day> initial_date;
    // GPS week-rollover repair. With initial_date, a receiver date is moved
    // forward by the number of 1024-week rollovers (0..3) that brings it
    // closest to initial_date. Without it, dates before this floor (a live
    // daemon may pass its build date) move forward by 1024 weeks until they are
    // not. With neither, receiver dates are taken as they are.
    std::optional<std::chrono::year_month_day> rollover_floor;
    std::size_t max_sentences_per_epoch = 128;  // bounds memory on a stuck time of day
};

// Parses "YYYY-M-D" (zero padding optional, as in gpsd "# Date:" headers).
std::optional<std::chrono::year_month_day> parse_iso_date(std::string_view text);

class EpochAssembler {
public:
    explicit EpochAssembler(EpochOptions options = {});

    // Feeds one decoded sentence received at t_rx. Completed epochs are
    // appended to `out` as GnssFix (then GnssSky), device left empty.
    void push(nmea::Sentence sentence, hal::MonoTime t_rx, std::vector<hal::Measurement>& out);
    // Emits the epoch being assembled, if any.
    void flush(std::vector<hal::Measurement>& out);

    // The learned cycle-ending sentence key ("GPGSA", "GPGSV" = last GSV part), if any.
    const std::optional<std::string>& cycle_end() const { return cycle_end_; }
    std::size_t dropped_sentences() const { return dropped_; }

private:
    struct Epoch {
        std::optional<nmea::TimeOfDay> tod;
        std::vector<nmea::Sentence> sentences;
        hal::MonoTime t_rx{};
        std::string last_key;
        bool empty() const { return sentences.empty(); }
    };

    void finish(Epoch& epoch, std::vector<hal::Measurement>& out);
    std::optional<std::chrono::year_month_day> epoch_date(const Epoch& epoch);
    std::chrono::year_month_day fix_rollover(std::chrono::year_month_day d) const;

    EpochOptions options_;
    Epoch current_;
    std::optional<Epoch> emitted_;  // last epoch emitted early, until the next one has a time
    std::optional<std::string> cycle_end_;
    std::optional<std::chrono::year_month_day> last_date_;
    std::optional<nmea::TimeOfDay> last_tod_;
    std::size_t dropped_ = 0;
};

}  // namespace seampos::drivers::gnss
