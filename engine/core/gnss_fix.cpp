#include "engine/core/gnss_fix.hpp"

#include <cmath>
#include <numbers>

namespace seampos::engine {

namespace {

// A 2D fix constrains no height: give "up" a deliberately loose sigma so the
// covariance stays positive definite without claiming knowledge we lack.
constexpr double kUnknownHeightSigma_m = 100.0;

bool positive(const std::optional<double>& v) { return v.has_value() && *v > 0.0; }

bool is_differential(const hal::GnssFix& g) {
    using Q = hal::GnssQuality;
    return g.quality == Q::Differential || g.quality == Q::RtkFixed || g.quality == Q::RtkFloat;
}

// Horizontal covariance from a GST error ellipse (semi-axes 1 sigma, orientation
// of the major axis clockwise from true north).
Eigen::Matrix2d ellipse_covariance(double major_m, double minor_m, double orientation_deg) {
    const double theta = orientation_deg * std::numbers::pi / 180.0;
    Eigen::Vector2d major_dir(std::sin(theta), std::cos(theta));  // (east, north)
    Eigen::Vector2d minor_dir(std::cos(theta), -std::sin(theta));
    return major_m * major_m * major_dir * major_dir.transpose() +
           minor_m * minor_m * minor_dir * minor_dir.transpose();
}

std::optional<Eigen::Matrix2d> horizontal_from_gst(const hal::GnssErrorStats& e) {
    if (positive(e.std_major_m) && positive(e.std_minor_m) && e.major_orientation_deg) {
        return ellipse_covariance(*e.std_major_m, *e.std_minor_m, *e.major_orientation_deg);
    }
    if (positive(e.std_lat_m) && positive(e.std_lon_m)) {
        Eigen::Matrix2d c = Eigen::Matrix2d::Zero();
        c(0, 0) = *e.std_lon_m * *e.std_lon_m;
        c(1, 1) = *e.std_lat_m * *e.std_lat_m;
        return c;
    }
    return std::nullopt;
}

}  // namespace

Eigen::Matrix3d gnss_covariance(const hal::GnssFix& g, const GnssErrorModel& model) {
    const double uere = is_differential(g) ? model.uere_dgps_m : model.uere_m;
    const double hdop = positive(g.hdop) ? *g.hdop : model.default_hdop;
    Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();

    const auto gst = g.errors ? horizontal_from_gst(*g.errors) : std::nullopt;
    if (gst) {
        cov.topLeftCorner<2, 2>() = *gst;
    } else {
        // HDOP^2 = (var_e + var_n) / UERE^2, shared equally between the axes.
        const double axis_var = hdop * hdop * uere * uere / 2.0;
        cov(0, 0) = axis_var;
        cov(1, 1) = axis_var;
    }

    double sigma_up = kUnknownHeightSigma_m;
    if (g.mode == hal::FixMode::Fix3D) {
        if (g.errors && positive(g.errors->std_alt_m)) {
            sigma_up = *g.errors->std_alt_m;
        } else if (positive(g.vdop)) {
            sigma_up = *g.vdop * uere;
        } else {
            sigma_up = model.vdop_over_hdop * hdop * uere;
        }
    }
    cov(2, 2) = sigma_up * sigma_up;
    return cov;
}

std::optional<Fix> GnssFixBuilder::from_gnss(const hal::GnssFix& g, const LocalFrame& frame) const {
    if (!g.lat_deg || !g.lon_deg) return std::nullopt;
    if (g.mode != hal::FixMode::Fix2D && g.mode != hal::FixMode::Fix3D) return std::nullopt;

    Fix fix;
    fix.device = g.device;
    fix.t_mono = g.t_rx;
    fix.t_utc = g.t_utc;
    fix.mode = g.mode;
    fix.source = FixSource::Gnss;
    if (g.quality) fix.status = static_cast<int>(*g.quality);
    fix.lat_deg = *g.lat_deg;
    fix.lon_deg = *g.lon_deg;
    fix.alt_msl_m = g.alt_msl_m;
    if (g.alt_msl_m && g.geoid_sep_m) fix.alt_hae_m = *g.alt_msl_m + *g.geoid_sep_m;
    fix.speed_mps = g.speed_mps;
    fix.track_deg = g.track_deg;

    // A 2D fix has no height: place it on the frame's origin height.
    double h = frame.origin().h_m;
    if (g.mode == hal::FixMode::Fix3D) h = fix.alt_hae_m.value_or(g.alt_msl_m.value_or(h));
    fix.enu_m = frame.to_enu({fix.lat_deg, fix.lon_deg, h});
    fix.cov_enu_m2 = gnss_covariance(g, model_);
    return fix;
}

}  // namespace seampos::engine
