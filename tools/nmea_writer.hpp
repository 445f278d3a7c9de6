// Writes NMEA 0183 sentences (for the demo generator and tests): field formatting
// and the XOR checksum. Output sentences have no CR/LF; the caller frames them.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace seampos::tools::nmea {

// XOR of the bytes between '$' (or '!') and '*', the NMEA checksum.
std::uint8_t checksum(std::string_view body);
// "$" body "*HH".
std::string sentence(std::string_view body);
// True if `line` is "$...*HH" with a matching checksum.
bool checksum_ok(std::string_view line);

// hhmmss.ss of a UTC time (ns since 1970).
std::string time_field(std::int64_t utc_ns);
// ddmmyy of a UTC time.
std::string date_field(std::int64_t utc_ns);
// "ddmm.mmmmm,N" / "dddmm.mmmmm,E".
std::string lat_field(double lat_deg);
std::string lon_field(double lon_deg);
std::string fixed(double value, int decimals);

struct Position {
    std::int64_t utc_ns = 0;
    double lat_deg = 0.0;
    double lon_deg = 0.0;
    double alt_msl_m = 0.0;
    double geoid_sep_m = 0.0;
    double speed_mps = 0.0;
    double track_deg = 0.0;
    int sats_used = 0;
    double hdop = 0.0;
};
struct SkySat {
    int prn = 0;
    int elevation_deg = 0;
    int azimuth_deg = 0;
    int snr_dbhz = 0;
};
struct ErrorSigmas {
    double rms_m = 0.0;
    double major_m = 0.0;
    double minor_m = 0.0;
    double orientation_deg = 0.0;
    double lat_m = 0.0;
    double lon_m = 0.0;
    double alt_m = 0.0;
};

std::string gga(std::string_view talker, const Position& p);
std::string rmc(std::string_view talker, const Position& p);
std::string gsa(std::string_view talker, const std::vector<int>& prns, double pdop, double hdop,
                double vdop);
std::string gst(std::string_view talker, std::int64_t utc_ns, const ErrorSigmas& e);
// As many GSV sentences as needed, four satellites each.
std::vector<std::string> gsv(std::string_view talker, const std::vector<SkySat>& sats);

}  // namespace seampos::tools::nmea
