// NMEA byte stream -> measurements: line framing (bounded), sentence decoding
// (pure functions in nmea.hpp) and fix-cycle assembly (nmea_epoch.hpp). A live
// tty and a replayed recording both run through this one class.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "drivers/gnss/nmea_epoch.hpp"
#include "hal/source.hpp"

namespace seampos::drivers::gnss {

inline constexpr std::string_view kNmeaStream = "gnss.nmea";  // recording file name

struct NmeaStreamOptions {
    std::size_t max_line_bytes = 256;  // NMEA allows 82; proprietary sentences run longer
    EpochOptions epoch;                // initial date for date-less logs, etc.
};

struct NmeaStreamCounters {
    std::uint64_t lines = 0;
    std::uint64_t sentences_ok = 0;
    std::uint64_t dropped_no_checksum = 0;
    std::uint64_t dropped_bad_checksum = 0;
    std::uint64_t dropped_overlong = 0;
    std::uint64_t dropped_not_nmea = 0;     // non-empty line with no '$'/'!' at all
    std::uint64_t dropped_malformed = 0;    // framing ok, fields unusable
    std::uint64_t ignored_unsupported = 0;  // valid sentence of a type we do not use
    std::uint64_t fixes = 0;
    std::uint64_t skies = 0;
};

class NmeaStreamDecoder {
public:
    NmeaStreamDecoder(std::string device, hal::MeasurementSink& sink,
                      NmeaStreamOptions options = {});
    // Raw bytes as read from a device. Each complete line goes to `tap` (if any,
    // stream kNmeaStream, without its CR/LF) and then to push_line().
    void push_bytes(std::span<const char> bytes, hal::MonoTime t_rx, hal::RawTap* tap);
    // One framed line without its terminator, as stored in a recording.
    void push_line(std::string_view line, hal::MonoTime t_rx);
    // End of input or a long silence: emit the epoch being assembled, if any.
    void flush(hal::MonoTime now);
    // Drops a partial line (device lost); keeps epoch state.
    void reset_framing();
    const NmeaStreamCounters& counters() const { return counters_; }
    hal::Counters counter_list() const;

private:
    std::string device_;
    hal::MeasurementSink& sink_;
    NmeaStreamOptions options_;
    std::string partial_;
    bool discarding_overlong_ = false;
    EpochAssembler assembler_;
    NmeaStreamCounters counters_;
    std::vector<nmea::LinePiece> pieces_;  // reused per line
    std::vector<hal::Measurement> out_;    // reused per line

    void decode_piece(const nmea::LinePiece& piece, hal::MonoTime t_rx);
    void emit();
};

}  // namespace seampos::drivers::gnss
