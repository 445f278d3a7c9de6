// NMEA 0183 sentence decoding: pure functions from text to typed sentences.
// No I/O, no state, no exceptions: bad input yields a DecodeError.
#pragma once

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "hal/measurement.hpp"

namespace seampos::drivers::gnss::nmea {

// Longest sentence decode_sentence() accepts ("$" to checksum). NMEA allows 82
// characters; proprietary and high-precision sentences run longer.
inline constexpr std::size_t kMaxSentenceChars = 512;

using TimeOfDay = std::chrono::nanoseconds;  // since 00:00:00 UTC of the sentence's day

// ---- framing ---------------------------------------------------------------

// One piece of a line: a checksum-valid sentence or a rejected fragment.
struct LinePiece {
    enum class Kind : std::uint8_t { Sentence, NoChecksum, BadChecksum };
    Kind kind = Kind::Sentence;
    std::string_view text;  // from its '$' or '!' (for a sentence: through "*hh")
};

// Splits a framed line into sentences. Each '$' or '!' starts a candidate that
// runs to the first "*hh" after it; a candidate whose checksum verifies is a
// sentence and scanning resumes after it, otherwise the candidate is a rejected
// fragment and scanning resumes at the next '$'/'!'. So leading garbage
// ("r$GPRMC", binary junk), two sentences run together, and a truncated
// sentence followed by a complete one all yield every intact sentence.
// Returns false when the line has no '$' or '!' at all (not NMEA text).
bool split_line(std::string_view line, std::vector<LinePiece>& out);

// XOR of the characters between the leading '$'/'!' and '*'.
std::uint8_t checksum(std::string_view body);

// ---- sentences -------------------------------------------------------------

// The GNSS a talker ID stands for, in the receiver's talker convention:
// GP GL GA GB GQ GI GN pass through; BD -> GB (BeiDou's older talker),
// PQ -> GQ (Quectel's QZSS talker), anything else passes through unchanged.
std::string gnss_of_talker(std::string_view talker);

// GGA: time, position, fix quality.
struct Gga {
    std::string talker;
    std::optional<TimeOfDay> time;
    std::optional<double> lat_deg;
    std::optional<double> lon_deg;
    std::optional<hal::GnssQuality> quality;
    std::optional<int> sats_used;
    std::optional<double> hdop;
    std::optional<double> alt_msl_m;
    std::optional<double> geoid_sep_m;
};

// A date field that may be absent, valid or present but unusable ("2208-1").
struct DateField {
    std::optional<std::chrono::year_month_day> date;
    bool malformed = false;
};

// RMC: recommended minimum (time, date, status, position, speed, track).
struct Rmc {
    std::string talker;
    std::optional<TimeOfDay> time;
    bool valid = false;       // status 'A' and mode indicator not 'N'
    char mode_indicator = 0;  // NMEA 2.3 field (A D E F M N P R S), 0 when absent
    std::optional<double> lat_deg;
    std::optional<double> lon_deg;
    std::optional<double> speed_mps;
    std::optional<double> track_deg;
    DateField date;  // two-digit years: 80..99 -> 19xx, 00..79 -> 20xx (no rollover fix here)
    std::optional<double> magvar_deg;  // east positive
};

// GSA: fix type, satellites used, DOPs.
struct Gsa {
    std::string talker;
    std::optional<int> fix_type;  // 1 no fix, 2 2D, 3 3D
    std::vector<int> prns;
    std::optional<double> pdop;
    std::optional<double> hdop;
    std::optional<double> vdop;
    std::optional<int> system_id;  // NMEA 4.10 field 18: 1 GP 2 GL 3 GA 4 GB 5 GQ 6 GI
};

// One GSV message (part `index` of `total`).
struct Gsv {
    std::string talker;
    int total = 0;
    int index = 0;
    std::optional<int> in_view;
    std::vector<hal::SatelliteInView> satellites;  // gnss filled from the talker
    std::optional<int> signal_id;                  // NMEA 4.10 trailing field
};

// GST: pseudorange error statistics.
struct Gst {
    std::string talker;
    std::optional<TimeOfDay> time;
    hal::GnssErrorStats errors;
};

// ZDA: time and four-digit-year date.
struct Zda {
    std::string talker;
    std::optional<TimeOfDay> time;
    DateField date;
};

// VTG: track and speed over ground.
struct Vtg {
    std::string talker;
    std::optional<double> track_deg;
    std::optional<double> speed_mps;  // from km/h, else knots
    char mode_indicator = 0;
};

// GLL: position and time.
struct Gll {
    std::string talker;
    std::optional<double> lat_deg;
    std::optional<double> lon_deg;
    std::optional<TimeOfDay> time;
    bool valid = false;  // status 'A' and mode not 'N'
};

// GNS: multi-constellation fix data.
struct Gns {
    std::string talker;
    std::optional<TimeOfDay> time;
    std::optional<double> lat_deg;
    std::optional<double> lon_deg;
    std::string mode;  // one character per constellation (N = no fix)
    std::optional<int> sats_used;
    std::optional<double> hdop;
    std::optional<double> alt_msl_m;
    std::optional<double> geoid_sep_m;
    bool valid() const { return mode.find_first_not_of('N') != std::string::npos; }
};

using Sentence = std::variant<Gga, Rmc, Gsa, Gsv, Gst, Zda, Vtg, Gll, Gns>;

enum class DecodeError : std::uint8_t {
    None,
    NoChecksum,   // no "*hh" at the end
    BadChecksum,  // "*hh" does not match
    TooLong,      // over kMaxSentenceChars
    Malformed,    // checksum ok, fields unusable
    Unsupported,  // valid sentence of a type not decoded (proprietary, TXT, GBS, ...)
};

struct DecodeResult {
    std::optional<Sentence> sentence;
    DecodeError error = DecodeError::None;
};

// Decodes one sentence "$TTSSS,...*hh" (no leading garbage, no CR/LF).
DecodeResult decode_sentence(std::string_view sentence);

const char* to_string(DecodeError e);

// The talker+type key ("GPGGA") of a decoded sentence.
std::string sentence_key(const Sentence& s);

// The sentence's own time of day, for those that carry one.
std::optional<TimeOfDay> time_of(const Sentence& s);

}  // namespace seampos::drivers::gnss::nmea
