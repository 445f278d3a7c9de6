// Pure conversion of libgps's decoded state (struct gps_data_t, libgps 3.22 /
// API 11) into hal measurements. No I/O: the gpsd source does the socket work,
// and tests fill a gps_data_t by hand.
//
// Error figures: a GnssFix's `errors` are 1-sigma receiver statistics. gpsd's
// GST (NMEA GST or a binary equivalent) gives exactly that and is always used.
// gpsd's epx/epy/epv are its own DOP x UERE model at ~95 % confidence (or a
// receiver's accuracy estimate; a client cannot tell which), so they are used
// only when asked (ep_errors): sigma = ep / 1.96 per axis, the 95 % two-sided
// quantile of a normal distribution. Otherwise the engine applies its own
// calibrated DOP model to the DOPs from gpsd's latest SKY.
#pragma once

#include <gps.h>

#include <optional>
#include <string>
#include <string_view>

#include "hal/measurement.hpp"
#include "hal/time.hpp"

namespace seampos::drivers::gnss {

// What one line from gpsd is; libgps parses it but does not say which class it was.
enum class GpsdClass : std::uint8_t { Tpv, Sky, Gst, Version, Devices, Watch, Error, Nmea, Other };

GpsdClass classify_gpsd_line(std::string_view line);

struct GpsdDecodeOptions {
    bool ep_errors = false;  // fill errors from epx/epy/epv when no GST matches
};

// 1-sigma from one of gpsd's ~95 % one-axis figures.
inline constexpr double kGpsdEp95PerSigma = 1.96;

// A finite double, or nothing (libgps marks "not given" as NaN).
std::optional<double> finite_or_none(double v);

// A timespec as UTC ns; nothing for the zero time (libgps's "no time") or a bad tv_nsec.
std::optional<hal::UtcTime> utc_from_timespec(const timespec& ts);

// gpsd's fix status (STATUS_*) as the NMEA GGA quality it came from.
std::optional<hal::GnssQuality> quality_from_gpsd_status(int status);

// The NMEA talker that gpsd's u-blox-style gnssid corresponds to ("GP", "GL", ...).
std::string talker_for_gnssid(unsigned char gnssid);

// A TPV (data.fix) as a GnssFix, with DOPs and the used-satellite count from the
// latest SKY (libgps keeps them in data.dop / data.satellites_used) and, when
// gst (a GST decoded earlier) is given, its errors. Nothing for mode 0 (not seen).
std::optional<hal::GnssFix> decode_tpv(const gps_data_t& data, const std::string& device,
                                       hal::MonoTime t_rx,
                                       const std::optional<hal::GnssErrorStats>& gst,
                                       const GpsdDecodeOptions& options = {});

// The SKY's satellites (data.skyview) and DOPs; nothing when no satellite is listed.
std::optional<hal::GnssSky> decode_sky(const gps_data_t& data, const std::string& device,
                                       hal::MonoTime t_rx);

// A GST (data.gst) as 1-sigma error statistics; nothing when no figure is finite.
std::optional<hal::GnssErrorStats> decode_gst(const gps_data_t& data);

// Whether a GST taken at gst_time belongs to a TPV at fix_time (same receiver
// epoch, which gpsd may report on either side of the TPV).
bool gst_matches_fix(std::optional<hal::UtcTime> gst_time, std::optional<hal::UtcTime> fix_time);

}  // namespace seampos::drivers::gnss
