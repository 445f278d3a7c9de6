#include "drivers/gnss/nmea.hpp"

#include <array>
#include <charconv>
#include <cmath>
#include <system_error>

namespace seampos::drivers::gnss::nmea {
namespace {

using std::chrono::day;
using std::chrono::month;
using std::chrono::year;
using std::chrono::year_month_day;

bool is_start(char c) { return c == '$' || c == '!'; }

int hex_value(char c) {
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    return -1;
}

// Position of the first '*' at or after `from` that is followed by two hex digits.
std::size_t find_checksum_star(std::string_view s, std::size_t from) {
    for (std::size_t i = s.find('*', from); i != std::string_view::npos; i = s.find('*', i + 1)) {
        if (i + 2 < s.size() && hex_value(s[i + 1]) >= 0 && hex_value(s[i + 2]) >= 0) return i;
    }
    return std::string_view::npos;
}

bool checksum_matches(std::string_view s, std::size_t star) {
    const int want = hex_value(s[star + 1]) * 16 + hex_value(s[star + 2]);
    return checksum(s.substr(1, star - 1)) == want;
}

// ---- fields ---------------------------------------------------------------

constexpr std::size_t kMaxFields = 48;

struct Fields {
    std::array<std::string_view, kMaxFields> f{};
    std::size_t n = 0;
    std::string_view operator[](std::size_t i) const { return i < n ? f[i] : std::string_view{}; }
};

// Splits "TTSSS,a,b,...,z" (between '$' and '*'); false when over kMaxFields.
bool split_fields(std::string_view body, Fields& out) {
    std::size_t start = 0;
    while (true) {
        if (out.n == kMaxFields) return false;
        const std::size_t comma = body.find(',', start);
        out.f[out.n++] = body.substr(start, comma == std::string_view::npos ? comma : comma - start);
        if (comma == std::string_view::npos) return true;
        start = comma + 1;
    }
}

// Field parsers: an empty field leaves `out` empty and succeeds; a non-empty
// field that does not parse fails, which makes the whole sentence malformed.
bool parse_double(std::string_view s, std::optional<double>& out) {
    out.reset();
    if (s.empty()) return true;
    double v = 0;
    const auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
    if (ec != std::errc{} || p != s.data() + s.size() || !std::isfinite(v)) return false;
    out = v;
    return true;
}

bool parse_int(std::string_view s, std::optional<int>& out) {
    out.reset();
    if (s.empty()) return true;
    int v = 0;
    const auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
    if (ec != std::errc{} || p != s.data() + s.size()) return false;
    out = v;
    return true;
}

bool all_digits(std::string_view s) {
    for (char c : s) {
        if (c < '0' || c > '9') return false;
    }
    return !s.empty();
}

int two_digits(std::string_view s) { return (s[0] - '0') * 10 + (s[1] - '0'); }

// hhmmss[.f...]; the fraction is read as an integer so no rounding creeps in.
bool parse_time(std::string_view s, std::optional<TimeOfDay>& out) {
    out.reset();
    if (s.empty()) return true;
    const std::size_t dot = s.find('.');
    const std::string_view whole = s.substr(0, dot);
    if (whole.size() != 6 || !all_digits(whole)) return false;
    const int hh = two_digits(whole.substr(0, 2));
    const int mm = two_digits(whole.substr(2, 2));
    const int ss = two_digits(whole.substr(4, 2));
    if (hh > 23 || mm > 59 || ss > 60) return false;  // 60: leap second
    std::int64_t frac_ns = 0;
    if (dot != std::string_view::npos) {
        const std::string_view frac = s.substr(dot + 1);
        if (!frac.empty() && !all_digits(frac)) return false;
        std::int64_t scale = 100'000'000;
        for (std::size_t i = 0; i < frac.size() && i < 9; ++i, scale /= 10) {
            frac_ns += (frac[i] - '0') * scale;
        }
    }
    out = std::chrono::hours{hh} + std::chrono::minutes{mm} + std::chrono::seconds{ss} +
          std::chrono::nanoseconds{frac_ns};
    return true;
}

// (d)ddmm.mmmm... with its hemisphere letter; any number of decimals.
bool parse_coord(std::string_view value, std::string_view hemi, bool is_lat,
                 std::optional<double>& out) {
    out.reset();
    if (value.empty() && hemi.empty()) return true;
    std::optional<double> raw;
    if (!parse_double(value, raw) || !raw || *raw < 0) return false;
    const double degrees = std::floor(*raw / 100.0);
    const double minutes = *raw - degrees * 100.0;
    if (minutes >= 60.0 || degrees > (is_lat ? 90.0 : 180.0)) return false;
    double v = degrees + minutes / 60.0;
    if (v > (is_lat ? 90.0 : 180.0)) return false;
    if (hemi == (is_lat ? "S" : "W")) {
        v = -v;
    } else if (hemi != (is_lat ? "N" : "E")) {
        return false;
    }
    out = v;
    return true;
}

bool make_date(int y, int m, int d, DateField& out) {
    const year_month_day ymd{year{y}, month{static_cast<unsigned>(m)},
                             day{static_cast<unsigned>(d)}};
    if (m < 1 || m > 12 || d < 1 || d > 31 || !ymd.ok()) {
        out.malformed = true;
        return true;
    }
    out.date = ymd;
    return true;
}

// RMC ddmmyy. A garbled date (seen after week rollovers) is kept as "malformed"
// rather than failing the sentence: its position and time are still good.
void parse_rmc_date(std::string_view s, DateField& out) {
    out = {};
    if (s.empty()) return;
    if (s.size() != 6 || !all_digits(s)) {
        out.malformed = true;
        return;
    }
    const int yy = two_digits(s.substr(4, 2));
    make_date(yy >= 80 ? 1900 + yy : 2000 + yy, two_digits(s.substr(2, 2)),
              two_digits(s.substr(0, 2)), out);
}

bool parse_magvar(std::string_view value, std::string_view dir, std::optional<double>& out) {
    if (!parse_double(value, out)) return false;
    if (out && dir == "W") *out = -*out;
    return true;
}

char single_char(std::string_view s) { return s.size() == 1 ? s[0] : '\0'; }

constexpr double kMpsPerKnot = 1852.0 / 3600.0;
constexpr double kMpsPerKmh = 1000.0 / 3600.0;

// ---- per-sentence decoders (f[0] is the address field "TTSSS") -----------

std::optional<Sentence> decode_gga(const Fields& f, std::string talker) {
    Gga g;
    g.talker = std::move(talker);
    std::optional<int> q;
    if (!parse_time(f[1], g.time) || !parse_coord(f[2], f[3], true, g.lat_deg) ||
        !parse_coord(f[4], f[5], false, g.lon_deg) || !parse_int(f[6], q) ||
        !parse_int(f[7], g.sats_used) || !parse_double(f[8], g.hdop) ||
        !parse_double(f[9], g.alt_msl_m) || !parse_double(f[11], g.geoid_sep_m)) {
        return std::nullopt;
    }
    if (q) {
        if (*q < 0 || *q > 8) return std::nullopt;
        g.quality = static_cast<hal::GnssQuality>(*q);
    }
    return g;
}

std::optional<Sentence> decode_rmc(const Fields& f, std::string talker) {
    Rmc r;
    r.talker = std::move(talker);
    if (!parse_time(f[1], r.time) || !parse_coord(f[3], f[4], true, r.lat_deg) ||
        !parse_coord(f[5], f[6], false, r.lon_deg) || !parse_double(f[7], r.speed_mps) ||
        !parse_double(f[8], r.track_deg) || !parse_magvar(f[10], f[11], r.magvar_deg)) {
        return std::nullopt;
    }
    parse_rmc_date(f[9], r.date);
    if (r.speed_mps) *r.speed_mps *= kMpsPerKnot;
    r.mode_indicator = single_char(f[12]);
    r.valid = f[2] == "A" && r.mode_indicator != 'N';
    return r;
}

std::optional<Sentence> decode_gsa(const Fields& f, std::string talker) {
    Gsa g;
    g.talker = std::move(talker);
    if (!parse_int(f[2], g.fix_type) || !parse_double(f[15], g.pdop) ||
        !parse_double(f[16], g.hdop) || !parse_double(f[17], g.vdop)) {
        return std::nullopt;
    }
    for (std::size_t i = 3; i < 15; ++i) {
        std::optional<int> prn;
        if (!parse_int(f[i], prn)) return std::nullopt;
        if (prn) g.prns.push_back(*prn);
    }
    // Field 18 is the NMEA 4.10 system ID; some receivers put other things there.
    std::optional<int> sys;
    if (parse_int(f[18], sys) && sys && *sys >= 1 && *sys <= 6) g.system_id = sys;
    return g;
}

std::optional<Sentence> decode_gsv(const Fields& f, std::string talker) {
    Gsv g;
    g.talker = std::move(talker);
    std::optional<int> total;
    std::optional<int> index;
    if (f.n < 4 || !parse_int(f[1], total) || !parse_int(f[2], index) || !parse_int(f[3], g.in_view) ||
        !total || !index || *index < 1 || *index > *total) {
        return std::nullopt;
    }
    g.total = *total;
    g.index = *index;
    const std::size_t n = f.n - 4;
    if (n % 4 == 1 && !parse_int(f[f.n - 1], g.signal_id)) return std::nullopt;
    const std::string gnss = gnss_of_talker(g.talker);
    for (std::size_t i = 4; i + 3 < f.n; i += 4) {
        std::optional<int> prn;
        hal::SatelliteInView sat;
        sat.gnss = gnss;
        if (!parse_int(f[i], prn) || !parse_double(f[i + 1], sat.elevation_deg) ||
            !parse_double(f[i + 2], sat.azimuth_deg) || !parse_double(f[i + 3], sat.snr_dbhz)) {
            return std::nullopt;
        }
        if (!prn) continue;  // empty slot in the last message
        sat.prn = *prn;
        g.satellites.push_back(std::move(sat));
    }
    return g;
}

std::optional<Sentence> decode_gst(const Fields& f, std::string talker) {
    Gst g;
    g.talker = std::move(talker);
    hal::GnssErrorStats& e = g.errors;
    if (!parse_time(f[1], g.time) || !parse_double(f[2], e.rms_range_m) ||
        !parse_double(f[3], e.std_major_m) || !parse_double(f[4], e.std_minor_m) ||
        !parse_double(f[5], e.major_orientation_deg) || !parse_double(f[6], e.std_lat_m) ||
        !parse_double(f[7], e.std_lon_m) || !parse_double(f[8], e.std_alt_m)) {
        return std::nullopt;
    }
    return g;
}

std::optional<Sentence> decode_zda(const Fields& f, std::string talker) {
    Zda z;
    z.talker = std::move(talker);
    if (!parse_time(f[1], z.time)) return std::nullopt;
    if (f[2].empty() && f[3].empty() && f[4].empty()) return z;
    if (f[2].size() != 2 || f[3].size() != 2 || f[4].size() != 4 || !all_digits(f[2]) ||
        !all_digits(f[3]) || !all_digits(f[4])) {
        z.date.malformed = true;
        return z;
    }
    make_date(two_digits(f[4].substr(0, 2)) * 100 + two_digits(f[4].substr(2, 2)),
              two_digits(f[3]), two_digits(f[2]), z.date);
    return z;
}

std::optional<Sentence> decode_vtg(const Fields& f, std::string talker) {
    Vtg v;
    v.talker = std::move(talker);
    // NMEA 2.x: track,T,track,M,knots,N,kmh,K[,mode]; NMEA 1.x: track,track,knots,kmh.
    const bool lettered = f[2] == "T" || f[4] == "M" || f[6] == "N" || f[8] == "K";
    std::optional<double> knots;
    std::optional<double> kmh;
    if (lettered) {
        if (!parse_double(f[1], v.track_deg) || !parse_double(f[5], knots) ||
            !parse_double(f[7], kmh)) {
            return std::nullopt;
        }
        v.mode_indicator = single_char(f[9]);
    } else if (!parse_double(f[1], v.track_deg) || !parse_double(f[3], knots) ||
               !parse_double(f[4], kmh)) {
        return std::nullopt;
    }
    if (kmh) {
        v.speed_mps = *kmh * kMpsPerKmh;
    } else if (knots) {
        v.speed_mps = *knots * kMpsPerKnot;
    }
    return v;
}

std::optional<Sentence> decode_gll(const Fields& f, std::string talker) {
    Gll g;
    g.talker = std::move(talker);
    if (!parse_coord(f[1], f[2], true, g.lat_deg) || !parse_coord(f[3], f[4], false, g.lon_deg) ||
        !parse_time(f[5], g.time)) {
        return std::nullopt;
    }
    g.valid = f[6] == "A" && single_char(f[7]) != 'N';
    return g;
}

std::optional<Sentence> decode_gns(const Fields& f, std::string talker) {
    Gns g;
    g.talker = std::move(talker);
    if (!parse_time(f[1], g.time) || !parse_coord(f[2], f[3], true, g.lat_deg) ||
        !parse_coord(f[4], f[5], false, g.lon_deg) || !parse_int(f[7], g.sats_used) ||
        !parse_double(f[8], g.hdop) || !parse_double(f[9], g.alt_msl_m) ||
        !parse_double(f[10], g.geoid_sep_m)) {
        return std::nullopt;
    }
    g.mode = std::string(f[6]);
    return g;
}

using Decoder = std::optional<Sentence> (*)(const Fields&, std::string);

Decoder decoder_for(std::string_view type) {
    struct Entry {
        std::string_view type;
        Decoder fn;
    };
    static constexpr std::array<Entry, 9> kTable{{
        {"GGA", decode_gga}, {"RMC", decode_rmc}, {"GSA", decode_gsa},
        {"GSV", decode_gsv}, {"GST", decode_gst}, {"ZDA", decode_zda},
        {"VTG", decode_vtg}, {"GLL", decode_gll}, {"GNS", decode_gns},
    }};
    for (const Entry& e : kTable) {
        if (e.type == type) return e.fn;
    }
    return nullptr;
}

bool is_upper_alnum(char c) { return (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9'); }

}  // namespace

std::uint8_t checksum(std::string_view body) {
    std::uint8_t sum = 0;
    for (char c : body) sum ^= static_cast<std::uint8_t>(c);
    return sum;
}

bool split_line(std::string_view line, std::vector<LinePiece>& out) {
    out.clear();
    std::size_t i = 0;
    bool any_start = false;
    while (true) {
        while (i < line.size() && !is_start(line[i])) ++i;
        if (i >= line.size()) return any_start;
        any_start = true;
        std::size_t next = i + 1;
        while (next < line.size() && !is_start(line[next])) ++next;
        const std::size_t star = find_checksum_star(line, i + 1);
        const bool own_star = star != std::string_view::npos && star < next;
        if (own_star && checksum_matches(line.substr(i), star - i)) {
            out.push_back({LinePiece::Kind::Sentence, line.substr(i, star + 3 - i)});
            i = star + 3;
            continue;
        }
        // A checksum that lies beyond the next start belongs to that sentence.
        out.push_back({own_star ? LinePiece::Kind::BadChecksum : LinePiece::Kind::NoChecksum,
                       line.substr(i, next - i)});
        i = next;
    }
}

std::string gnss_of_talker(std::string_view talker) {
    if (talker == "BD") return "GB";
    if (talker == "PQ") return "GQ";
    return std::string(talker);
}

DecodeResult decode_sentence(std::string_view s) {
    if (s.size() > kMaxSentenceChars) return {std::nullopt, DecodeError::TooLong};
    if (s.empty() || !is_start(s[0])) return {std::nullopt, DecodeError::Malformed};
    const std::size_t star = s.size() >= 3 ? s.size() - 3 : std::string_view::npos;
    if (star == std::string_view::npos || s[star] != '*' || hex_value(s[star + 1]) < 0 ||
        hex_value(s[star + 2]) < 0) {
        return {std::nullopt, DecodeError::NoChecksum};
    }
    if (!checksum_matches(s, star)) return {std::nullopt, DecodeError::BadChecksum};
    Fields f;
    if (!split_fields(s.substr(1, star - 1), f)) return {std::nullopt, DecodeError::Malformed};
    const std::string_view addr = f[0];
    if (s[0] == '!' || addr.size() != 5 || addr[0] == 'P') {
        return {std::nullopt, DecodeError::Unsupported};  // AIS, proprietary $P...
    }
    for (char c : addr) {
        if (!is_upper_alnum(c)) return {std::nullopt, DecodeError::Malformed};
    }
    const Decoder fn = decoder_for(addr.substr(2));
    if (fn == nullptr) return {std::nullopt, DecodeError::Unsupported};
    std::optional<Sentence> out = fn(f, std::string(addr.substr(0, 2)));
    if (!out) return {std::nullopt, DecodeError::Malformed};
    return {std::move(out), DecodeError::None};
}

const char* to_string(DecodeError e) {
    switch (e) {
        case DecodeError::None: return "none";
        case DecodeError::NoChecksum: return "no_checksum";
        case DecodeError::BadChecksum: return "bad_checksum";
        case DecodeError::TooLong: return "too_long";
        case DecodeError::Malformed: return "malformed";
        case DecodeError::Unsupported: return "unsupported";
    }
    return "unknown";
}

std::string sentence_key(const Sentence& s) {
    static constexpr std::array<std::string_view, 9> kTypes{"GGA", "RMC", "GSA", "GSV", "GST",
                                                            "ZDA", "VTG", "GLL", "GNS"};
    std::string key = std::visit([](const auto& x) { return x.talker; }, s);
    key += kTypes[s.index()];
    return key;
}

std::optional<TimeOfDay> time_of(const Sentence& s) {
    return std::visit(
        [](const auto& x) -> std::optional<TimeOfDay> {
            if constexpr (requires { x.time; }) {
                return x.time;
            } else {
                return std::nullopt;
            }
        },
        s);
}

}  // namespace seampos::drivers::gnss::nmea
