#include "tools/eval/eval_score.hpp"

#include <Eigen/Dense>
#include <algorithm>

#include "engine/estimation/crlb.hpp"
#include "tools/sim/core_gnss.hpp"

namespace seampos::eval {

std::optional<double> NoiseModel::gnss_uere_m(const std::string& zone, const Eigen::Vector2d& truth_m) const {
    if (!world) return std::nullopt;
    sim::DeviceState state;
    state.position_m = Eigen::Vector3d(truth_m.x(), truth_m.y(), 0.0);
    state.zone = zone;
    const sim::GnssZoneModel z = sim::zone_model(*world, error_model, state);
    if (!z.available || !(z.uere_m > 0.0)) return std::nullopt;
    return z.uere_m;
}

namespace {

std::optional<double> geometry_hdop(const hal::GnssSky& sky) {
    std::vector<engine::crlb::AzEl> used;
    for (const auto& s : sky.satellites) {
        if (s.used && s.azimuth_deg && s.elevation_deg) used.push_back({*s.azimuth_deg, *s.elevation_deg});
    }
    const auto d = engine::crlb::dop(used);
    return d.bounded ? std::optional<double>(d.hdop) : std::nullopt;
}

std::optional<double> horizontal_nees(const Eigen::Vector2d& e, const Eigen::Matrix3d& cov) {
    const Eigen::Matrix2d p = cov.topLeftCorner<2, 2>();
    const Eigen::LDLT<Eigen::Matrix2d> ldlt(p);
    // A covariance that is not positive definite cannot normalise an error.
    if (ldlt.info() != Eigen::Success || !ldlt.isPositive() || !(p.determinant() > 0.0)) return std::nullopt;
    return e.dot(ldlt.solve(e));
}

}  // namespace

std::optional<double> fix_hdop(const FixRecord& r) {
    if (r.geometry) {
        if (auto h = geometry_hdop(*r.geometry)) return h;
    }
    if (r.sky && r.sky->hdop && *r.sky->hdop > 0.0) return *r.sky->hdop;
    return std::nullopt;
}

std::vector<ScoredFix> score_fixes(const ReplayRun& run, const std::map<std::string, DeviceTruth>& truth,
                                   const NoiseModel& noise, const std::vector<std::string>& modules,
                                   ScoreCounts& counts, FixSet set) {
    std::vector<ScoredFix> out;
    for (const auto& dev : run.devices) {
        const auto t = truth.find(dev.id);
        for (const auto& r : set == FixSet::Published ? dev.fixes : dev.module_fixes) {
            const std::string source = engine::to_string(r.fix.source);
            if (!modules.empty() && std::find(modules.begin(), modules.end(), source) == modules.end()) {
                ++counts.filtered;
                continue;
            }
            if (!r.t_utc_ns) { ++counts.undated; continue; }
            const auto p = t == truth.end() ? std::nullopt : t->second.at(*r.t_utc_ns);
            if (!p) { ++counts.outside_truth; continue; }
            ScoredFix s;
            s.device = dev.id;
            s.t_ns = *r.t_utc_ns;
            s.source = source;
            s.zone = t->second.zone_at(s.t_ns);
            s.east_m = r.fix.enu_m.x();
            s.north_m = r.fix.enu_m.y();
            const Eigen::Vector2d e = r.fix.enu_m.head<2>() - *p;
            s.error_east_m = e.x();
            s.error_north_m = e.y();
            s.error_m = e.norm();
            s.eph_m = engine::error_figures(r.fix.cov_enu_m2).eph_m;
            s.nees = horizontal_nees(e, r.fix.cov_enu_m2);
            if (r.fix.source == engine::FixSource::Gnss) {
                const auto uere = noise.gnss_uere_m(s.zone, *p);
                const auto hdop = fix_hdop(r);
                if (uere && hdop) s.crlb_m = *uere * *hdop;
            } else if (r.fix.source == engine::FixSource::Wifi && noise.scenario) {
                const Eigen::Vector3d at(p->x(), p->y(), t->second.up_at(s.t_ns));
                s.crlb_m = wifi_fix_bound(r.heard, noise.ap_truth, at, *noise.scenario, noise.wifi_device_bias);
            }
            out.push_back(std::move(s));
            ++counts.scored;
        }
    }
    return out;
}

}  // namespace seampos::eval
