#include "tools/nmea_writer.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

namespace seampos::tools::nmea {

std::uint8_t checksum(std::string_view body) {
    std::uint8_t x = 0;
    for (char c : body) x = static_cast<std::uint8_t>(x ^ static_cast<std::uint8_t>(c));
    return x;
}

std::string sentence(std::string_view body) {
    char tail[8];
    std::snprintf(tail, sizeof tail, "*%02X", checksum(body));
    // Appended piece by piece: GCC 12 at -O3 reports a false -Wrestrict on
    // `"literal" + std::string` (GCC bug 105651).
    std::string out;
    out.reserve(1 + body.size() + 3);
    return out.append("$").append(body).append(tail);
}

bool checksum_ok(std::string_view line) {
    if (line.size() < 4 || (line[0] != '$' && line[0] != '!')) return false;
    const auto star = line.rfind('*');
    if (star == std::string_view::npos || star + 3 != line.size()) return false;
    unsigned value = 0;
    if (std::sscanf(std::string(line.substr(star + 1)).c_str(), "%2X", &value) != 1) return false;
    return checksum(line.substr(1, star - 1)) == value;
}

namespace {
constexpr std::int64_t kNsPerDay = 86'400'000'000'000;
}

std::string time_field(std::int64_t utc_ns) {
    const std::int64_t of_day = ((utc_ns % kNsPerDay) + kNsPerDay) % kNsPerDay;
    const std::int64_t cs = of_day / 10'000'000;  // centiseconds, truncated as receivers do
    char buf[16];
    std::snprintf(buf, sizeof buf, "%02lld%02lld%02lld.%02lld", static_cast<long long>(cs / 360000),
                  static_cast<long long>(cs / 6000 % 60), static_cast<long long>(cs / 100 % 60),
                  static_cast<long long>(cs % 100));
    return buf;
}

std::string date_field(std::int64_t utc_ns) {
    using namespace std::chrono;
    const auto days = floor<std::chrono::days>(sys_time<nanoseconds>(nanoseconds(utc_ns)));
    const year_month_day ymd{days};
    char buf[16];
    const int yy = (static_cast<int>(ymd.year()) % 100 + 100) % 100;  // also for years before 0
    std::snprintf(buf, sizeof buf, "%02u%02u%02d", static_cast<unsigned>(ymd.day()),
                  static_cast<unsigned>(ymd.month()), yy);
    return buf;
}

namespace {
std::string angle_field(double deg, int deg_digits, char pos, char neg) {
    const double a = std::fabs(deg);
    int whole = static_cast<int>(a);
    double minutes = (a - whole) * 60.0;
    // Rounded to 5 decimals first, so 59.999999 carries into the degrees.
    minutes = std::round(minutes * 1e5) / 1e5;
    if (minutes >= 60.0) {
        minutes -= 60.0;
        ++whole;
    }
    char buf[32];
    std::snprintf(buf, sizeof buf, "%0*d%08.5f,%c", deg_digits, whole, minutes, deg < 0 ? neg : pos);
    return buf;
}
}  // namespace

std::string lat_field(double lat_deg) { return angle_field(lat_deg, 2, 'N', 'S'); }
std::string lon_field(double lon_deg) { return angle_field(lon_deg, 3, 'E', 'W'); }

std::string fixed(double value, int decimals) {
    char buf[48];
    std::snprintf(buf, sizeof buf, "%.*f", decimals, value);
    return buf;
}

std::string gga(std::string_view talker, const Position& p) {
    char sats[8];
    std::snprintf(sats, sizeof sats, "%02d", p.sats_used);
    return sentence(std::string(talker) + "GGA," + time_field(p.utc_ns) + "," + lat_field(p.lat_deg) +
                    "," + lon_field(p.lon_deg) + ",1," + sats + "," + fixed(p.hdop, 2) + "," +
                    fixed(p.alt_msl_m, 1) + ",M," + fixed(p.geoid_sep_m, 1) + ",M,,");
}

std::string rmc(std::string_view talker, const Position& p) {
    constexpr double kKnotsPerMps = 3600.0 / 1852.0;
    return sentence(std::string(talker) + "RMC," + time_field(p.utc_ns) + ",A," + lat_field(p.lat_deg) +
                    "," + lon_field(p.lon_deg) + "," + fixed(p.speed_mps * kKnotsPerMps, 2) + "," +
                    fixed(p.track_deg, 1) + "," + date_field(p.utc_ns) + ",,,A");
}

std::string gsa(std::string_view talker, const std::vector<int>& prns, double pdop, double hdop,
                double vdop) {
    std::string body = std::string(talker) + "GSA,A,3";
    for (std::size_t i = 0; i < 12; ++i) {
        body += ",";
        if (i < prns.size()) {
            char buf[8];
            std::snprintf(buf, sizeof buf, "%02d", prns[i]);
            body += buf;
        }
    }
    return sentence(body + "," + fixed(pdop, 2) + "," + fixed(hdop, 2) + "," + fixed(vdop, 2));
}

std::string gst(std::string_view talker, std::int64_t utc_ns, const ErrorSigmas& e) {
    return sentence(std::string(talker) + "GST," + time_field(utc_ns) + "," + fixed(e.rms_m, 1) + "," +
                    fixed(e.major_m, 1) + "," + fixed(e.minor_m, 1) + "," +
                    fixed(e.orientation_deg, 1) + "," + fixed(e.lat_m, 1) + "," + fixed(e.lon_m, 1) +
                    "," + fixed(e.alt_m, 1));
}

std::vector<std::string> gsv(std::string_view talker, const std::vector<SkySat>& sats) {
    const std::size_t total = (sats.size() + 3) / 4;
    std::vector<std::string> out;
    for (std::size_t m = 0; m < std::max<std::size_t>(total, 1); ++m) {
        char head[64];
        std::snprintf(head, sizeof head, "GSV,%zu,%zu,%02zu", std::max<std::size_t>(total, 1), m + 1,
                      sats.size());
        std::string body = std::string(talker) + head;
        for (std::size_t i = m * 4; i < std::min(sats.size(), m * 4 + 4); ++i) {
            char sat[32];
            std::snprintf(sat, sizeof sat, ",%02d,%02d,%03d,%02d", sats[i].prn, sats[i].elevation_deg,
                          sats[i].azimuth_deg, sats[i].snr_dbhz);
            body += sat;
        }
        out.push_back(sentence(body));
    }
    return out;
}

}  // namespace seampos::tools::nmea
