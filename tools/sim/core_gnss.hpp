// The pieces of the GNSS model (docs/simulator.md, "GNSS model"): the satellite
// sky every device shares, each device's per-satellite pseudorange errors, and
// the least-squares position error they make. Pure computation, no files.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "tools/nmea_writer.hpp"
#include "tools/sim/random.hpp"
#include "tools/sim/world.hpp"

namespace seampos::sim {

class Sky {
public:
    // Drawn from make_rng(seed, "sky"): distinct PRNs 1..32, azimuth uniform,
    // sin(elevation) uniform above the mask, each azimuth drifting at +-sky_drift.
    Sky(const GnssSpec& spec, std::uint64_t seed);
    std::size_t size() const { return sats_.size(); }
    std::vector<int> prns() const;
    // Azimuth and elevation at t_s rounded to whole degrees, as GSV carries them;
    // the geometry uses the rounded angles so GSV reproduces it exactly.
    std::vector<tools::nmea::SkySat> nmea_view(double t_s) const;
    // Rows [-e, -n, -u, 1] (unit line of sight in ENU, receiver clock) at t_s.
    Eigen::Matrix<double, Eigen::Dynamic, 4> geometry(double t_s) const;

private:
    struct Sat {
        int prn;
        double az0_deg;
        double el_deg;
        double az_rate_deg_per_s;
    };
    std::vector<Sat> sats_;
};

// Geometry matrix of satellites at (azimuth, elevation) in degrees.
Eigen::Matrix<double, Eigen::Dynamic, 4> geometry_matrix(const std::vector<tools::nmea::SkySat>& sats);

struct GnssEpochError {
    Eigen::Vector3d position_error_m = Eigen::Vector3d::Zero();  // ENU
    Eigen::Matrix4d cofactor = Eigen::Matrix4d::Identity();      // (H^T H)^-1
    double uere_m = 0.0;
    double pdop = 0.0;
    double hdop = 0.0;
    double vdop = 0.0;
    tools::nmea::ErrorSigmas sigmas;  // GST: from uere^2 (H^T H)^-1, the exact error covariance
};

// Each satellite's pseudorange error is uere x z, z a unit first-order Gauss-Markov
// process (correlation time tau_s); the position error is the least-squares
// solution (H^T H)^-1 H^T eps, whose covariance is uere^2 (H^T H)^-1.
class GnssErrorProcess {
public:
    GnssErrorProcess(const GnssSpec& spec, std::uint64_t seed, std::size_t device);
    // Advances every satellite's process to t_s (always, fix or not, so streams stay aligned).
    GnssEpochError step(const Sky& sky, double t_s, const GnssZoneModel& zone);

private:
    Rng rng_;
    std::vector<double> z_;
    double last_t_s_ = 0.0;
    bool started_ = false;
};

// Error statistics of a cofactor matrix scaled by uere (DOPs, GST sigmas).
GnssEpochError epoch_statistics(const Eigen::Matrix4d& cofactor, double uere_m);

// The zone's model at the device, adjusted for the error model (realistic: phone-grade, worse near walls).
GnssZoneModel zone_model(const World& world, ErrorModel model, const DeviceState& truth);

}  // namespace seampos::sim
