// Measurement types: what every driver emits and the engine consumes.
// Plain data, units in the names, no I/O and no logic.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "hal/time.hpp"
#include "hal/wifi.hpp"

namespace seampos::hal {

// gpsd's mode numbers, so they pass straight to TPV.mode.
enum class FixMode : std::uint8_t { Unknown = 0, NoFix = 1, Fix2D = 2, Fix3D = 3 };

// NMEA GGA quality indicator (also how gpsd derives TPV.status).
enum class GnssQuality : std::uint8_t {
    Invalid = 0, Autonomous = 1, Differential = 2, PpsFix = 3, RtkFixed = 4,
    RtkFloat = 5, DeadReckoning = 6, Manual = 7, Simulated = 8,
};

// Receiver-reported error statistics (NMEA GST), 1-sigma, metres.
struct GnssErrorStats {
    std::optional<double> rms_range_m;
    std::optional<double> std_major_m;
    std::optional<double> std_minor_m;
    std::optional<double> major_orientation_deg;  // from true north
    std::optional<double> std_lat_m;
    std::optional<double> std_lon_m;
    std::optional<double> std_alt_m;
};

// One receiver epoch, assembled from the sentences that share its time
// (GGA/RMC/GSA/GST/VTG/GLL/ZDA). Fields the receiver did not give are empty.
struct GnssFix {
    std::string device;                 // recording device id / configured name
    MonoTime t_rx;                      // receive time of the sentence that closed the epoch
    std::optional<UtcTime> t_utc;       // the epoch's own time, when date and time are known
    FixMode mode = FixMode::Unknown;
    std::optional<GnssQuality> quality;
    std::optional<double> lat_deg;      // WGS84
    std::optional<double> lon_deg;
    std::optional<double> alt_msl_m;    // above mean sea level (geoid)
    std::optional<double> geoid_sep_m;  // geoid above ellipsoid; alt_hae = alt_msl + geoid_sep
    std::optional<double> speed_mps;    // over ground
    std::optional<double> track_deg;    // course over ground, true
    std::optional<double> magvar_deg;   // east positive
    std::optional<double> hdop;
    std::optional<double> vdop;
    std::optional<double> pdop;
    std::optional<int> sats_used;
    std::optional<GnssErrorStats> errors;  // from GST
};

struct SatelliteInView {
    std::string gnss;  // "GP", "GL", "GA", "GB", "GQ", ... (talker of its GSV)
    int prn = 0;
    std::optional<double> elevation_deg;
    std::optional<double> azimuth_deg;
    std::optional<double> snr_dbhz;
    bool used = false;  // listed in a GSA of the same epoch
};

// Satellites in view for one epoch (NMEA GSV, with GSA marking the used ones).
struct GnssSky {
    std::string device;
    MonoTime t_rx;
    std::optional<UtcTime> t_utc;
    std::vector<SatelliteInView> satellites;
    std::optional<double> hdop;
    std::optional<double> vdop;
    std::optional<double> pdop;
};

// A PPS assert edge in the device's monotonic clock.
struct PpsEdge {
    std::string device;
    MonoTime t_assert;
    std::uint64_t sequence = 0;
};

// A source's state change: device lost, recovered, opened, replay finished.
struct SourceEvent {
    enum class Kind : std::uint8_t { Opened, Lost, Recovered, Finished };
    std::string source;  // the Source::name()
    MonoTime t;
    Kind kind = Kind::Opened;
    std::string detail;  // human-readable reason (errno text, path)
};

// One scan of an inertial sensor (IIO accelerometer + gyroscope channels), in the
// device frame (x right, y forward, z up for a phone held flat), SI units.
// A channel the device lacks is NaN.
struct ImuSample {
    std::string device;
    MonoTime t;                          // the scan's IIO timestamp (CLOCK_MONOTONIC)
    std::array<double, 3> accel_mps2{};  // specific force, includes gravity
    std::array<double, 3> gyro_radps{};  // angular rate
};

using Measurement =
    std::variant<GnssFix, GnssSky, PpsEdge, SourceEvent, ImuSample, WifiBeacon, WifiRange>;

}  // namespace seampos::hal
