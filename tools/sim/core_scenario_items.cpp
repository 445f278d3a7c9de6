#include "tools/sim/core_scenario_items.hpp"

#include <cctype>
#include <cstdio>
#include <set>

#include "drivers/replay/recording.hpp"
#include "hal/address.hpp"

namespace seampos::sim {

namespace {

std::string indexed(std::string_view key, std::size_t i) {
    return std::string(key) + "[" + std::to_string(i) + "]";
}

// Locally administered addresses from an index: 02:5E:A0:<kind>:<hi>:<lo>.
std::string address(unsigned kind, std::size_t index, bool local) {
    char buf[24];
    std::snprintf(buf, sizeof buf, "%02X:5E:A0:%02X:%02X:%02X", local ? 0x02U : 0x00U, kind,
                  static_cast<unsigned>((index >> 8) & 0xff), static_cast<unsigned>(index & 0xff));
    return buf;
}

void read_mac(TomlReader& r, std::string_view key, std::string& out) {
    if (r.str(key, out) && !hal::MacAddress::parse(out)) r.fail(key, "expected a MAC address such as 02:5E:A0:00:01:01");
}

void read_wall(TomlReader& r, Scenario& s) {
    Wall w;
    if (!r.vec2("a", w.a_m)) r.fail("a", "required");
    if (!r.vec2("b", w.b_m)) r.fail("b", "required");
    r.str("type", w.type);
    if (w.type != "thick" && w.type != "thin") r.fail("type", "expected \"thick\" or \"thin\"");
    r.finish();
    s.walls.push_back(std::move(w));
}

void read_zone(TomlReader& r, Scenario& s) {
    Zone z;
    if (!r.str("name", z.name) || z.name.empty()) r.fail("name", "required");
    if (z.name == "outdoor") r.fail("name", "\"outdoor\" is every point outside the zones");
    if (!r.points("polygon", z.polygon_m) || z.polygon_m.size() < 3) r.fail("polygon", "needs 3 or more points");
    r.finish();
    s.zones.push_back(std::move(z));
}

void read_ap(TomlReader& r, Scenario& s, std::size_t i) {
    ApSpec ap;
    ap.bssid = address(0x01, i + 1, true);
    ap.ssid = "seampos-ap" + std::to_string(i + 1);
    read_mac(r, "bssid", ap.bssid);
    r.str("ssid", ap.ssid);
    if (ap.ssid.size() > 32) r.fail("ssid", "longer than 32 bytes");
    if (!r.vec3("position", ap.position_m)) r.fail("position", "required");
    r.number("clock_offset_ppm", ap.clock_offset_ppm, -1000.0, 1000.0);
    r.integer("channel", ap.channel, 1, 196);
    r.number("tx_power_dbm", ap.tx_power_dbm, -30.0, 40.0);
    r.integer("beacon_interval_tu", ap.beacon_interval_tu, 1, 65535);
    r.boolean("ftm_responder", ap.ftm_responder);
    r.finish();
    s.aps.push_back(std::move(ap));
}

Motion::Kind motion_kind(TomlReader& r) {
    std::string kind = "static";
    r.str("motion", kind);
    if (kind == "static") return Motion::Kind::Static;
    if (kind == "waypoints") return Motion::Kind::Waypoints;
    if (kind == "random") return Motion::Kind::Random;
    r.fail("motion", "expected \"static\", \"waypoints\" or \"random\"");
}

void read_motion(TomlReader& r, Motion& m) {
    m.kind = motion_kind(r);
    r.points("waypoints", m.waypoints_m);
    Eigen::Vector2d position;
    if (r.vec2("position", position)) {
        if (!m.waypoints_m.empty()) r.fail("position", "give either position or waypoints");
        m.waypoints_m.push_back(position);
    }
    if (const auto* n = r.peek("pause_s"); n != nullptr && n->is_number()) {
        double pause = 0.0;
        r.number("pause_s", pause, 0.0, 1e6);
        m.pause_s.assign(std::max<std::size_t>(m.waypoints_m.size(), 1), pause);
    } else {
        r.numbers("pause_s", m.pause_s);
        for (double p : m.pause_s) {
            if (p < 0.0) r.fail("pause_s", "pauses must not be negative");
        }
    }
    r.boolean("loop", m.loop);
    r.number("speed_mps", m.speed_mps, 0.01, 100.0);
    r.number("start_s", m.start_s, 0.0, 1e7);
    r.vec2("box_min", m.box_min_m);
    r.vec2("box_max", m.box_max_m);
    r.number("random_pause_s", m.random_pause_s, 0.0, 1e6);
    if (m.kind != Motion::Kind::Random && m.waypoints_m.empty()) r.fail("waypoints", "required (or position)");
    if (m.kind == Motion::Kind::Random &&
        (m.box_max_m.x() <= m.box_min_m.x() || m.box_max_m.y() <= m.box_min_m.y())) {
        r.fail("box_max", "must be above box_min in both east and north");
    }
}

// Keys a [[device]] and a [[device_group]] share: motion, height, sources.
void read_common(TomlReader& r, DeviceSpec& d) {
    read_motion(r, d.motion);
    r.number("height_m", d.height_m, -100.0, 1000.0);
    std::vector<std::string> sources;
    if (r.strings("sources", sources)) {
        d.has_gnss = d.has_wifi = d.has_bt = d.has_imu = false;
        for (const auto& src : sources) {
            if (src == "gnss") d.has_gnss = true;
            else if (src == "wifi") d.has_wifi = true;
            else if (src == "bt") d.has_bt = true;
            else if (src == "imu") d.has_imu = true;
            else r.fail("sources", "unknown source '" + src + "' (gnss, wifi, bt, imu)");
        }
    }
}

void read_clock(TomlReader& r, DeviceSpec& d) {
    d.clock_drift_set = r.number("clock_drift_ppm", d.clock_drift_ppm, -1000.0, 1000.0);
    r.integer("mono_start_ns", d.mono_start_ns, 0, INT64_MAX / 2);
}

void read_device(TomlReader& r, std::vector<DeviceSpec>& out) {
    DeviceSpec d;
    if (!r.str("id", d.id)) r.fail("id", "required");
    read_mac(r, "bd_addr", d.bd_addr);
    read_mac(r, "wifi_mac", d.wifi_mac);
    read_common(r, d);
    read_clock(r, d);
    r.finish();
    out.push_back(std::move(d));
}

void shift(Motion& m, const Eigen::Vector2d& by) {
    for (auto& p : m.waypoints_m) p += by;
    m.box_min_m += by;
    m.box_max_m += by;
}

// count devices <prefix><first_index + k>, member k shifted by k x offset_step and
// started k x start_s_step later; clocks and random walks differ by device index.
void read_group(TomlReader& r, std::vector<DeviceSpec>& out) {
    std::string prefix;
    if (!r.str("prefix", prefix)) r.fail("prefix", "required");
    int count = 0;
    if (!r.integer("count", count, 1, 10000)) r.fail("count", "required");
    int first = 0;
    r.integer("first_index", first, 0, 1000000);
    Eigen::Vector2d step = Eigen::Vector2d::Zero();
    r.vec2("offset_step", step);
    double start_step_s = 0.0;
    r.number("start_s_step", start_step_s, 0.0, 1e6);
    DeviceSpec proto;
    read_common(r, proto);
    r.finish();
    for (int k = 0; k < count; ++k) {
        DeviceSpec d = proto;
        d.id = prefix + std::to_string(first + k);
        shift(d.motion, step * k);
        d.motion.start_s += start_step_s * k;
        out.push_back(std::move(d));
    }
}

}  // namespace

void read_world_items(TomlReader& top, Scenario& s) {
    for (std::size_t i = 0; const auto* t : top.tables("wall")) {
        TomlReader r(*t, top.where(), indexed("wall", i++));
        read_wall(r, s);
    }
    for (std::size_t i = 0; const auto* t : top.tables("zone")) {
        TomlReader r(*t, top.where(), indexed("zone", i++));
        read_zone(r, s);
    }
    for (std::size_t i = 0; const auto* t : top.tables("ap")) {
        TomlReader r(*t, top.where(), indexed("ap", i));
        read_ap(r, s, i++);
    }
}

void read_devices(TomlReader& top, Scenario& s) {
    for (std::size_t i = 0; const auto* t : top.tables("device")) {
        TomlReader r(*t, top.where(), indexed("device", i++));
        read_device(r, s.devices);
    }
    for (std::size_t i = 0; const auto* t : top.tables("device_group")) {
        TomlReader r(*t, top.where(), indexed("device_group", i++));
        read_group(r, s.devices);
    }
    std::set<std::string> ids;
    for (std::size_t i = 0; i < s.devices.size(); ++i) {
        auto& d = s.devices[i];
        if (!drivers::replay::is_valid_device_id(d.id)) {
            throw ScenarioError(top.where() + ": device id '" + d.id + "': letters, digits, _ - . only");
        }
        if (!ids.insert(d.id).second) throw ScenarioError(top.where() + ": device id '" + d.id + "': used twice");
        if (d.bd_addr.empty()) d.bd_addr = address(0x00, i + 1, false);
        if (d.wifi_mac.empty()) d.wifi_mac = address(0x02, i + 1, true);
    }
}

}  // namespace seampos::sim
