// Ground truth of a scenario: motion legs, zones, walls, path loss, device clocks.
// docs/simulator.md ("World model", "Device clocks") documents every rule here.
#include "tools/sim/world.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "tools/sim/core_random.hpp"

namespace seampos::sim {

namespace {

constexpr double kNsPerS = 1e9;
using Leg = World::Leg;

std::int64_t to_ns(double s) { return std::llround(s * kNsPerS); }

double wrap_pi(double a) {
    a = std::fmod(a + std::numbers::pi, 2.0 * std::numbers::pi);
    if (a < 0) a += 2.0 * std::numbers::pi;
    return a - std::numbers::pi;
}

// Appends legs while building a device's timeline; `t_ns` is where the next leg starts.
struct LegBuilder {
    std::vector<Leg> legs;
    std::int64_t t_ns = 0;
    Eigen::Vector2d at = Eigen::Vector2d::Zero();

    void pause(double seconds) {
        const std::int64_t d = to_ns(seconds);
        if (d <= 0) return;
        legs.push_back({t_ns, t_ns + d, at, at, false, 0.0, 0.0});
        t_ns += d;
    }
    void walk(const Eigen::Vector2d& to, double speed_mps) {
        const double dist = (to - at).norm();
        const std::int64_t d = to_ns(dist / speed_mps);
        if (d <= 0) return;
        const double heading = std::atan2(to.y() - at.y(), to.x() - at.x());
        legs.push_back({t_ns, t_ns + d, at, to, true, heading, heading});
        t_ns += d;
        at = to;
    }
};

// Pauses keep the heading of the walk before them (the first walk's before any walk);
// each walk turns from the heading its predecessor ended with.
void fill_headings(std::vector<Leg>& legs) {
    double heading = 0.0;
    for (const auto& l : legs) {
        if (l.walking) {
            heading = l.heading_rad;
            break;
        }
    }
    for (auto& l : legs) {
        if (!l.walking) {
            l.heading_rad = l.turn_from_rad = heading;
            continue;
        }
        l.turn_from_rad = heading;
        const double turn = wrap_pi(l.heading_rad - heading);
        const double turn_s = std::fabs(turn) / World::kMaxTurnRateRadps;
        const double leg_s = static_cast<double>(l.t1_ns - l.t0_ns) / kNsPerS;
        // A leg shorter than its turn ends part-way round; the next walk turns on from there.
        heading = turn_s <= leg_s ? l.heading_rad
                                  : heading + std::copysign(World::kMaxTurnRateRadps * leg_s, turn);
    }
}

void build_waypoint_legs(const Motion& m, std::int64_t end_ns, LegBuilder& b) {
    const auto pause_at = [&](std::size_t k) { return k < m.pause_s.size() ? m.pause_s[k] : 0.0; };
    b.pause(pause_at(0));
    const std::size_t n = m.waypoints_m.size();
    if (n < 2) return;
    std::size_t k = 1;
    // A loop of coincident points without pauses makes no progress; stop it.
    for (int guard = 0; b.t_ns < end_ns && guard < 10'000'000; ++guard) {
        const std::int64_t before = b.t_ns;
        b.walk(m.waypoints_m[k], m.speed_mps);
        b.pause(pause_at(k));
        if (++k == n) {
            if (!m.loop) break;
            k = 0;
        }
        if (b.t_ns == before && k == 1) break;
    }
}

void build_random_legs(const Motion& m, std::int64_t end_ns, Rng& rng, LegBuilder& b) {
    while (b.t_ns < end_ns) {
        const Eigen::Vector2d to(uniform(rng, m.box_min_m.x(), m.box_max_m.x()),
                                 uniform(rng, m.box_min_m.y(), m.box_max_m.y()));
        const std::int64_t before = b.t_ns;
        b.walk(to, m.speed_mps);
        b.pause(m.random_pause_s);
        if (b.t_ns == before) b.pause(1.0);
    }
}

std::vector<Leg> build_legs(const Motion& m, std::int64_t duration_ns, std::uint64_t seed, std::size_t index) {
    Rng rng = make_rng(seed, "motion", index);
    LegBuilder b;
    if (m.kind == Motion::Kind::Random && m.waypoints_m.empty()) {
        b.at = {uniform(rng, m.box_min_m.x(), m.box_max_m.x()), uniform(rng, m.box_min_m.y(), m.box_max_m.y())};
    } else if (!m.waypoints_m.empty()) {
        b.at = m.waypoints_m.front();
    }
    b.pause(m.start_s);
    if (m.kind == Motion::Kind::Waypoints) build_waypoint_legs(m, duration_ns, b);
    if (m.kind == Motion::Kind::Random) build_random_legs(m, duration_ns, rng, b);
    // Stand at the last point until well past the end, so every query finds a leg.
    b.pause(static_cast<double>(std::max<std::int64_t>(duration_ns - b.t_ns, 0)) / kNsPerS + 3600.0);
    fill_headings(b.legs);
    return b.legs;
}

double cross(const Eigen::Vector2d& a, const Eigen::Vector2d& b) { return a.x() * b.y() - a.y() * b.x(); }

// Segment p-q against wall a-b. The wall parameter is half-open [0, 1) so a path
// through the corner where two walls meet counts one wall, not two.
bool crosses(const Eigen::Vector2d& p, const Eigen::Vector2d& q, const Eigen::Vector2d& a,
             const Eigen::Vector2d& b) {
    const Eigen::Vector2d r = q - p;
    const Eigen::Vector2d s = b - a;
    const double denom = cross(r, s);
    if (std::fabs(denom) < 1e-12) return false;  // parallel (collinear grazing counts as no crossing)
    const double t = cross(a - p, s) / denom;
    const double u = cross(a - p, r) / denom;
    return t >= 0.0 && t <= 1.0 && u >= 0.0 && u < 1.0;
}

bool inside(const std::vector<Eigen::Vector2d>& poly, const Eigen::Vector2d& p) {
    bool in = false;
    for (std::size_t i = 0, j = poly.size() - 1; i < poly.size(); j = i++) {
        const auto& a = poly[i];
        const auto& b = poly[j];
        if ((a.y() > p.y()) != (b.y() > p.y()) &&
            p.x() < (b.x() - a.x()) * (p.y() - a.y()) / (b.y() - a.y()) + a.x()) {
            in = !in;
        }
    }
    return in;
}

}  // namespace

World::World(const Scenario& scenario, std::uint64_t seed) : scenario_(scenario), seed_(seed) {
    for (std::size_t i = 0; i < scenario_.devices.size(); ++i) {
        auto& d = scenario_.devices[i];
        legs_.push_back(build_legs(d.motion, duration_ns(), seed, i));
        // Both draws always happen, so giving one value never changes the other.
        Rng rng = make_rng(seed, "clock", i);
        const double drift = uniform(rng, -20.0, 20.0);
        const auto start = static_cast<std::int64_t>(uniform(rng, 3600.0, 48 * 3600.0) * kNsPerS);
        if (!d.clock_drift_set && d.clock_drift_ppm == 0.0) d.clock_drift_ppm = drift;
        if (d.mono_start_ns == 0) d.mono_start_ns = start;
        d.clock_drift_set = true;
        drift_ppm_.push_back(d.clock_drift_ppm);
        mono_start_ns_.push_back(d.mono_start_ns);
    }
}

std::int64_t World::duration_ns() const { return to_ns(scenario_.duration_s); }

DeviceState World::state(std::size_t i, std::int64_t t_ns) const {
    const auto& legs = legs_[i];
    auto it = std::upper_bound(legs.begin(), legs.end(), t_ns, [](std::int64_t t, const Leg& l) { return t < l.t0_ns; });
    const Leg& l = it == legs.begin() ? legs.front() : *std::prev(it);
    const double dt_s = static_cast<double>(std::clamp(t_ns, l.t0_ns, l.t1_ns) - l.t0_ns) / kNsPerS;
    const double leg_s = static_cast<double>(l.t1_ns - l.t0_ns) / kNsPerS;
    DeviceState s;
    const Eigen::Vector2d p = l.walking ? Eigen::Vector2d(l.p0_m + (l.p1_m - l.p0_m) * (dt_s / leg_s)) : l.p0_m;
    s.position_m = {p.x(), p.y(), scenario_.devices[i].height_m};
    s.walking = l.walking;
    s.velocity_mps = l.walking ? Eigen::Vector2d((l.p1_m - l.p0_m) / leg_s) : Eigen::Vector2d::Zero();
    s.heading_rad = l.heading_rad;
    const double turn = wrap_pi(l.heading_rad - l.turn_from_rad);
    if (l.walking && dt_s < std::fabs(turn) / kMaxTurnRateRadps) {
        s.turn_rate_radps = std::copysign(kMaxTurnRateRadps, turn);
        s.heading_rad = wrap_pi(l.turn_from_rad + s.turn_rate_radps * dt_s);
    }
    s.zone = zone_at(p);
    return s;
}

std::string World::zone_at(const Eigen::Vector2d& p_m) const {
    for (const auto& z : scenario_.zones) {
        if (inside(z.polygon_m, p_m)) return z.name;
    }
    return "outdoor";
}

WallCount World::walls_between(const Eigen::Vector2d& a_m, const Eigen::Vector2d& b_m) const {
    WallCount c;
    for (const auto& w : scenario_.walls) {
        if (!crosses(a_m, b_m, w.a_m, w.b_m)) continue;
        (w.type == "thin" ? c.thin : c.thick) += 1;
    }
    return c;
}

double World::path_loss_db(const Eigen::Vector3d& a_m, const Eigen::Vector3d& b_m, double freq_mhz) const {
    const double d_km = std::max((a_m - b_m).norm(), 1.0) / 1000.0;
    const double free_space_db = 20.0 * std::log10(d_km) + 20.0 * std::log10(freq_mhz) + 32.44;
    const WallCount w = walls_between(a_m.head<2>(), b_m.head<2>());
    const auto& r = scenario_.radio;
    // L_c only on paths through walls: with no wall the link is free space (docs/simulator.md).
    const double lc_db = (w.thick + w.thin) > 0 ? r.lc_db : 0.0;
    return free_space_db + lc_db + w.thick * r.thick_wall_db + w.thin * r.thin_wall_db;
}

double World::distance_to_nearest_wall_m(const Eigen::Vector2d& p_m) const {
    double best = std::numeric_limits<double>::infinity();
    for (const auto& w : scenario_.walls) {
        const Eigen::Vector2d ab = w.b_m - w.a_m;
        const double len2 = ab.squaredNorm();
        const double t = len2 > 0 ? std::clamp((p_m - w.a_m).dot(ab) / len2, 0.0, 1.0) : 0.0;
        best = std::min(best, (p_m - (w.a_m + t * ab)).norm());
    }
    return best;
}

std::int64_t World::mono_ns(std::size_t i, std::int64_t t_ns) const {
    return mono_start_ns_[i] + t_ns + std::llround(static_cast<double>(t_ns) * drift_ppm_[i] * 1e-6);
}

std::int64_t World::true_from_mono_ns(std::size_t i, std::int64_t mono_ns_value) const {
    const double elapsed = static_cast<double>(mono_ns_value - mono_start_ns_[i]);
    std::int64_t t = std::llround(elapsed / (1.0 + drift_ppm_[i] * 1e-6));
    // The forward map rounds; step to the t whose reading is nearest.
    for (int k = 0; k < 4 && mono_ns(i, t) < mono_ns_value; ++k) ++t;
    for (int k = 0; k < 4 && mono_ns(i, t) > mono_ns_value; ++k) --t;
    return t;
}

}  // namespace seampos::sim
