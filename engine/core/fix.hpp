// The engine's output: one position fix with its covariance and the module
// that produced it. Published error figures are derived from cov_enu_m2 only.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <string>

#include "hal/measurement.hpp"
#include "hal/time.hpp"

namespace seampos::engine {

enum class FixSource : std::uint8_t { Gnss, Wifi, Sils, SilsAp, Unils };

const char* to_string(FixSource s);

struct Fix {
    std::string device;
    hal::MonoTime t_mono;           // when the engine had the data for this fix
    std::optional<hal::UtcTime> t_utc;
    hal::FixMode mode = hal::FixMode::NoFix;
    FixSource source = FixSource::Gnss;
    std::optional<int> status;      // gpsd TPV.status (from GGA quality)
    double lat_deg = 0.0;
    double lon_deg = 0.0;
    std::optional<double> alt_hae_m;
    std::optional<double> alt_msl_m;
    Eigen::Vector3d enu_m = Eigen::Vector3d::Zero();      // in the engine's local frame
    Eigen::Matrix3d cov_enu_m2 = Eigen::Matrix3d::Zero();  // ENU position covariance
    std::optional<double> speed_mps;
    std::optional<double> track_deg;
    std::optional<double> climb_mps;
};

// 95% (two-sided, per axis) error figures as gpsd publishes them, from the covariance.
struct ErrorFigures {
    double epx_m;  // east (longitude) 95%
    double epy_m;  // north (latitude) 95%
    double epv_m;  // up 95%
    double eph_m;  // horizontal 95% radius (from the 2D covariance)
};
ErrorFigures error_figures(const Eigen::Matrix3d& cov_enu_m2);

// √(σ_e² + σ_n²): the horizontal 1σ radius of an ENU covariance.
double horizontal_sigma_m(const Eigen::Matrix3d& cov_enu_m2);

}  // namespace seampos::engine
