#include "tools/sim/core_gnss.hpp"

#include <Eigen/Dense>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <numbers>

#include "tools/sim/core_random.hpp"

namespace seampos::sim {

namespace {
constexpr double kDeg = std::numbers::pi / 180.0;
}

Sky::Sky(const GnssSpec& spec, std::uint64_t seed) {
    Rng rng = make_rng(seed, "sky");
    std::vector<int> pool(32);
    for (int i = 0; i < 32; ++i) pool[static_cast<std::size_t>(i)] = i + 1;
    const double sin_mask = std::sin(spec.mask_deg * kDeg);
    const auto n = static_cast<std::size_t>(spec.satellites);
    for (std::size_t k = 0; k < n; ++k) {
        // Partial Fisher-Yates with our own uniform draw (std::uniform_int_distribution is not portable).
        const auto j = k + static_cast<std::size_t>(uniform01(rng) * static_cast<double>(pool.size() - k));
        std::swap(pool[k], pool[j]);
        Sat s{};
        s.prn = pool[k];
        s.az0_deg = uniform(rng, 0.0, 360.0);
        s.el_deg = std::asin(uniform(rng, sin_mask, 1.0)) / kDeg;
        s.az_rate_deg_per_s = (uniform01(rng) < 0.5 ? -1.0 : 1.0) * spec.sky_drift_deg_per_min / 60.0;
        sats_.push_back(s);
    }
    std::sort(sats_.begin(), sats_.end(), [](const Sat& a, const Sat& b) { return a.prn < b.prn; });
}

std::vector<int> Sky::prns() const {
    std::vector<int> out;
    for (const auto& s : sats_) out.push_back(s.prn);
    return out;
}

std::vector<tools::nmea::SkySat> Sky::nmea_view(double t_s) const {
    std::vector<tools::nmea::SkySat> out;
    for (const auto& s : sats_) {
        const double az = std::fmod(std::fmod(s.az0_deg + s.az_rate_deg_per_s * t_s, 360.0) + 360.0, 360.0);
        const int el = static_cast<int>(std::lround(s.el_deg));
        const int snr = static_cast<int>(std::lround(25.0 + 20.0 * std::sin(el * kDeg)));
        out.push_back({s.prn, el, static_cast<int>(std::lround(az)) % 360, snr});
    }
    return out;
}

Eigen::Matrix<double, Eigen::Dynamic, 4> geometry_matrix(const std::vector<tools::nmea::SkySat>& sats) {
    Eigen::Matrix<double, Eigen::Dynamic, 4> h(static_cast<Eigen::Index>(sats.size()), 4);
    for (std::size_t i = 0; i < sats.size(); ++i) {
        const double az = sats[i].azimuth_deg * kDeg;
        const double el = sats[i].elevation_deg * kDeg;
        const auto r = static_cast<Eigen::Index>(i);
        h.row(r) << -std::cos(el) * std::sin(az), -std::cos(el) * std::cos(az), -std::sin(el), 1.0;
    }
    return h;
}

Eigen::Matrix<double, Eigen::Dynamic, 4> Sky::geometry(double t_s) const { return geometry_matrix(nmea_view(t_s)); }

GnssEpochError epoch_statistics(const Eigen::Matrix4d& q, double uere_m) {
    GnssEpochError e;
    e.cofactor = q;
    e.uere_m = uere_m;
    e.hdop = std::sqrt(q(0, 0) + q(1, 1));
    e.vdop = std::sqrt(q(2, 2));
    e.pdop = std::sqrt(q(0, 0) + q(1, 1) + q(2, 2));
    const Eigen::Matrix2d h = q.topLeftCorner<2, 2>() * uere_m * uere_m;
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(h);
    const Eigen::Vector2d major_dir = eig.eigenvectors().col(1);  // (east, north)
    double orientation = std::atan2(major_dir.x(), major_dir.y()) / kDeg;  // from true north, clockwise
    orientation = std::fmod(orientation + 360.0, 180.0);
    e.sigmas.rms_m = uere_m;
    e.sigmas.major_m = std::sqrt(std::max(eig.eigenvalues()(1), 0.0));
    e.sigmas.minor_m = std::sqrt(std::max(eig.eigenvalues()(0), 0.0));
    e.sigmas.orientation_deg = orientation;
    e.sigmas.lat_m = std::sqrt(h(1, 1));
    e.sigmas.lon_m = std::sqrt(h(0, 0));
    e.sigmas.alt_m = uere_m * std::sqrt(q(2, 2));
    return e;
}

GnssErrorProcess::GnssErrorProcess(const GnssSpec& spec, std::uint64_t seed, std::size_t device)
    : rng_(make_rng(seed, "gnss", device)), z_(static_cast<std::size_t>(spec.satellites)) {}

GnssEpochError GnssErrorProcess::step(const Sky& sky, double t_s, const GnssZoneModel& zone) {
    if (!started_) {
        for (auto& z : z_) z = standard_normal(rng_);  // start from the stationary distribution
        started_ = true;
    } else {
        const double a = std::exp(-(t_s - last_t_s_) / zone.tau_s);
        const double b = std::sqrt(1.0 - a * a);
        for (auto& z : z_) z = a * z + b * standard_normal(rng_);
    }
    last_t_s_ = t_s;
    const auto h = sky.geometry(t_s);
    const Eigen::Matrix4d q = (h.transpose() * h).ldlt().solve(Eigen::Matrix4d::Identity());
    GnssEpochError e = epoch_statistics(q, zone.uere_m);
    const Eigen::VectorXd eps = Eigen::Map<const Eigen::VectorXd>(z_.data(), static_cast<Eigen::Index>(z_.size())) * zone.uere_m;
    const Eigen::Vector4d dx = q * h.transpose() * eps;
    e.position_error_m = dx.head<3>();
    return e;
}

GnssZoneModel zone_model(const World& world, ErrorModel model, const DeviceState& truth) {
    const GnssSpec& spec = world.scenario().gnss;
    const auto it = spec.zones.find(truth.zone);
    if (it == spec.zones.end()) return GnssZoneModel{false, 0.0, 20.0};  // indoors: no fix
    GnssZoneModel z = it->second;
    if (model == ErrorModel::Realistic && z.available) {
        const double d = world.distance_to_nearest_wall_m(truth.position_m.head<2>());
        const double near = std::isfinite(d) ? std::max(0.0, 1.0 - d / spec.near_wall_m) : 0.0;
        z.uere_m = z.uere_m * spec.realistic_uere_factor + spec.near_wall_extra_uere_m * near;
    }
    return z;
}

}  // namespace seampos::sim
