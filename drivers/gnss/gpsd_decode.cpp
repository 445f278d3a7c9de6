#include "drivers/gnss/gpsd_decode.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <utility>

namespace seampos::drivers::gnss {

namespace {

// A GST at most this far from a TPV describes the same, or the previous, epoch:
// gpsd emits GST when the receiver's GST sentence arrives, which may be after
// the TPV of its epoch, so the next TPV is the first one it can go with.
constexpr std::int64_t kGstMatchWindow_ns = hal::kNsPerSecond;

std::optional<double> positive_or_none(double v) {
    if (!std::isfinite(v) || v <= 0.0) return std::nullopt;
    return v;
}

void apply_ep_errors(const gps_fix_t& fix, hal::GnssFix& out) {
    const auto epx = positive_or_none(fix.epx);
    const auto epy = positive_or_none(fix.epy);
    if (!epx || !epy) return;
    hal::GnssErrorStats e;
    e.std_lon_m = *epx / kGpsdEp95PerSigma;
    e.std_lat_m = *epy / kGpsdEp95PerSigma;
    if (auto epv = positive_or_none(fix.epv)) e.std_alt_m = *epv / kGpsdEp95PerSigma;
    out.errors = e;
}

void apply_altitude(const gps_fix_t& fix, hal::GnssFix& out) {
    out.geoid_sep_m = finite_or_none(fix.geoid_sep);
    out.alt_msl_m = finite_or_none(fix.altMSL);
    // Older gpsd and some drivers give only HAE; MSL = HAE - geoid separation.
    if (!out.alt_msl_m && out.geoid_sep_m) {
        if (auto hae = finite_or_none(fix.altHAE)) out.alt_msl_m = *hae - *out.geoid_sep_m;
    }
}

}  // namespace

GpsdClass classify_gpsd_line(std::string_view line) {
    if (!line.empty() && (line.front() == '$' || line.front() == '!')) return GpsdClass::Nmea;
    if (line.empty() || line.front() != '{') return GpsdClass::Other;
    static constexpr std::array<std::pair<std::string_view, GpsdClass>, 7> kClasses{{
        {"TPV", GpsdClass::Tpv},         {"SKY", GpsdClass::Sky},
        {"GST", GpsdClass::Gst},         {"VERSION", GpsdClass::Version},
        {"DEVICES", GpsdClass::Devices}, {"WATCH", GpsdClass::Watch},
        {"ERROR", GpsdClass::Error},
    }};
    // gpsd writes "class" first and without spaces; tolerate it anywhere and a space.
    auto pos = line.find("\"class\"");
    if (pos == std::string_view::npos) return GpsdClass::Other;
    pos = line.find('"', line.find(':', pos));
    if (pos == std::string_view::npos) return GpsdClass::Other;
    const auto end = line.find('"', pos + 1);
    if (end == std::string_view::npos) return GpsdClass::Other;
    const std::string_view name = line.substr(pos + 1, end - pos - 1);
    for (const auto& [n, c] : kClasses) {
        if (n == name) return c;
    }
    return GpsdClass::Other;
}

std::optional<double> finite_or_none(double v) {
    if (!std::isfinite(v)) return std::nullopt;
    return v;
}

std::optional<hal::UtcTime> utc_from_timespec(const timespec& ts) {
    if (ts.tv_sec == 0 && ts.tv_nsec == 0) return std::nullopt;
    if (ts.tv_nsec < 0 || ts.tv_nsec >= hal::kNsPerSecond) return std::nullopt;
    const auto sec = static_cast<std::int64_t>(ts.tv_sec);
    // Beyond +-292 years the product overflows int64 ns.
    if (sec > 9'000'000'000LL || sec < -9'000'000'000LL) return std::nullopt;
    return hal::utc_from_ns(sec * hal::kNsPerSecond + static_cast<std::int64_t>(ts.tv_nsec));
}

std::optional<hal::GnssQuality> quality_from_gpsd_status(int status) {
    using Q = hal::GnssQuality;
    switch (status) {
        case STATUS_NO_FIX: return Q::Invalid;
        case STATUS_FIX: return Q::Autonomous;
        case STATUS_DGPS_FIX: return Q::Differential;
        case STATUS_RTK_FIX: return Q::RtkFixed;
        case STATUS_RTK_FLT: return Q::RtkFloat;
        case STATUS_DR: return Q::DeadReckoning;
        case STATUS_GNSSDR: return Q::Autonomous;  // GNSS fix aided by DR: still a GNSS fix
        case STATUS_TIME: return Q::Manual;
        case STATUS_SIM: return Q::Simulated;
        case STATUS_PPS_FIX: return Q::PpsFix;  // P(Y) code; GGA quality 3 means the same
        default: return std::nullopt;
    }
}

std::string talker_for_gnssid(unsigned char gnssid) {
    switch (gnssid) {
        case GNSSID_GLO: return "GL";
        case GNSSID_GAL: return "GA";
        case GNSSID_BD: return "GB";
        case GNSSID_QZSS: return "GQ";
        case GNSSID_IRNSS: return "GI";
        default: return "GP";  // GPS, and SBAS/IMES, which NMEA reports under GP
    }
}

std::optional<hal::GnssFix> decode_tpv(const gps_data_t& data, const std::string& device,
                                       hal::MonoTime t_rx,
                                       const std::optional<hal::GnssErrorStats>& gst,
                                       const GpsdDecodeOptions& options) {
    const gps_fix_t& fix = data.fix;
    if (fix.mode < MODE_NO_FIX || fix.mode > MODE_3D) return std::nullopt;
    hal::GnssFix out;
    out.device = device;
    out.t_rx = t_rx;
    out.t_utc = utc_from_timespec(fix.time);
    out.mode = static_cast<hal::FixMode>(fix.mode);
    out.quality = fix.mode >= MODE_2D ? quality_from_gpsd_status(fix.status)
                                      : std::optional<hal::GnssQuality>(hal::GnssQuality::Invalid);
    if (fix.mode >= MODE_2D) {
        out.lat_deg = finite_or_none(fix.latitude);
        out.lon_deg = finite_or_none(fix.longitude);
        if (out.lat_deg && (*out.lat_deg < -90.0 || *out.lat_deg > 90.0)) out.lat_deg.reset();
        if (out.lon_deg && (*out.lon_deg < -180.0 || *out.lon_deg > 180.0)) out.lon_deg.reset();
    }
    if (fix.mode == MODE_3D) apply_altitude(fix, out);
    out.speed_mps = finite_or_none(fix.speed);
    out.track_deg = finite_or_none(fix.track);
    out.magvar_deg = finite_or_none(fix.magnetic_var);
    out.hdop = positive_or_none(data.dop.hdop);
    out.vdop = positive_or_none(data.dop.vdop);
    out.pdop = positive_or_none(data.dop.pdop);
    if (data.satellites_used > 0) out.sats_used = data.satellites_used;
    if (gst) {
        out.errors = gst;
    } else if (options.ep_errors) {
        apply_ep_errors(fix, out);
    }
    return out;
}

std::optional<hal::GnssSky> decode_sky(const gps_data_t& data, const std::string& device,
                                       hal::MonoTime t_rx) {
    if (data.satellites_visible <= 0) return std::nullopt;
    hal::GnssSky sky;
    sky.device = device;
    sky.t_rx = t_rx;
    sky.t_utc = utc_from_timespec(data.skyview_time);
    const int n = std::min(data.satellites_visible, MAXCHANNELS);
    for (int i = 0; i < n; ++i) {
        const satellite_t& s = data.skyview[i];
        if (s.PRN <= 0) continue;  // an empty slot
        hal::SatelliteInView sat;
        sat.gnss = talker_for_gnssid(s.gnssid);
        sat.prn = s.PRN;
        sat.elevation_deg = finite_or_none(s.elevation);
        sat.azimuth_deg = finite_or_none(s.azimuth);
        if (std::isfinite(s.ss) && s.ss >= 0.0) sat.snr_dbhz = s.ss;
        sat.used = s.used;
        sky.satellites.push_back(std::move(sat));
    }
    if (sky.satellites.empty()) return std::nullopt;
    sky.hdop = positive_or_none(data.dop.hdop);
    sky.vdop = positive_or_none(data.dop.vdop);
    sky.pdop = positive_or_none(data.dop.pdop);
    return sky;
}

std::optional<hal::GnssErrorStats> decode_gst(const gps_data_t& data) {
    const gst_t& g = data.gst;
    hal::GnssErrorStats e;
    e.rms_range_m = positive_or_none(g.rms_deviation);
    e.std_major_m = positive_or_none(g.smajor_deviation);
    e.std_minor_m = positive_or_none(g.sminor_deviation);
    e.major_orientation_deg = finite_or_none(g.smajor_orientation);
    e.std_lat_m = positive_or_none(g.lat_err_deviation);
    e.std_lon_m = positive_or_none(g.lon_err_deviation);
    e.std_alt_m = positive_or_none(g.alt_err_deviation);
    if (!e.rms_range_m && !e.std_major_m && !e.std_minor_m && !e.std_lat_m && !e.std_lon_m &&
        !e.std_alt_m) {
        return std::nullopt;
    }
    return e;
}

bool gst_matches_fix(std::optional<hal::UtcTime> gst_time, std::optional<hal::UtcTime> fix_time) {
    if (!gst_time || !fix_time) return false;
    const std::int64_t dt = hal::to_ns(*fix_time) - hal::to_ns(*gst_time);
    return dt >= -kGstMatchWindow_ns && dt <= kGstMatchWindow_ns;
}

}  // namespace seampos::drivers::gnss
