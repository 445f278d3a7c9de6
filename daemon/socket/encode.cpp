// Encoders of the objects seamposd sends (gpsd JSON plus seampos's additions).
// Field names and units follow gpsd's protocol documentation; see
// docs/socket-api.md for every field.
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ctime>

#include "daemon/socket/protocol.hpp"

namespace seampos::daemon::protocol {
namespace {

// ordered_json keeps "class" first, as gpsd does, which keeps logs readable.
using ojson = nlohmann::ordered_json;

std::string line(const ojson& j) {
    std::string s = j.dump(-1, ' ', /*ensure_ascii=*/true,
                           ojson::error_handler_t::replace);
    s += "\r\n";
    return s;
}

void put_if(ojson& j, const char* key, const std::optional<double>& v) {
    if (v && std::isfinite(*v)) j[key] = *v;
}

void put_finite(ojson& j, const char* key, double v) {
    if (std::isfinite(v)) j[key] = v;
}

ojson tpv_object(const engine::Fix& fix, std::optional<double> ept_s) {
    ojson j;
    j["class"] = "TPV";
    j["device"] = fix.device;
    j["mode"] = static_cast<int>(fix.mode);
    if (fix.status) j["status"] = *fix.status;
    if (fix.t_utc) j["time"] = format_utc(*fix.t_utc);
    put_if(j, "ept", ept_s);
    const bool has_position = fix.mode == hal::FixMode::Fix2D || fix.mode == hal::FixMode::Fix3D;
    if (has_position) {
        put_finite(j, "lat", fix.lat_deg);
        put_finite(j, "lon", fix.lon_deg);
    }
    if (fix.mode == hal::FixMode::Fix3D) {
        put_if(j, "altHAE", fix.alt_hae_m);
        put_if(j, "altMSL", fix.alt_msl_m);
        put_if(j, "alt", fix.alt_msl_m);  // gpsd < 3.20 clients read "alt" (MSL)
    }
    if (has_position) {
        const engine::ErrorFigures e = engine::error_figures(fix.cov_enu_m2);
        put_finite(j, "epx", e.epx_m);
        put_finite(j, "epy", e.epy_m);
        if (fix.mode == hal::FixMode::Fix3D) put_finite(j, "epv", e.epv_m);
        put_finite(j, "eph", e.eph_m);
    }
    put_if(j, "track", fix.track_deg);
    put_if(j, "speed", fix.speed_mps);
    put_if(j, "climb", fix.climb_mps);
    j["source"] = engine::to_string(fix.source);
    if (has_position) {
        put_finite(j, "east_m", fix.enu_m.x());
        put_finite(j, "north_m", fix.enu_m.y());
        put_finite(j, "up_m", fix.enu_m.z());
        ojson cov = ojson::array();
        for (int r = 0; r < 3; ++r) {
            for (int c = 0; c < 3; ++c) cov.push_back(fix.cov_enu_m2(r, c));
        }
        j["cov_enu_m2"] = std::move(cov);
    }
    return j;
}

// Splits ns since the epoch into gpsd's (sec, nsec) with 0 <= nsec < 1e9.
void put_sec_nsec(ojson& j, const char* sec_key, const char* nsec_key, std::int64_t ns) {
    std::int64_t sec = ns / hal::kNsPerSecond;
    std::int64_t nsec = ns % hal::kNsPerSecond;
    if (nsec < 0) {
        nsec += hal::kNsPerSecond;
        --sec;
    }
    j[sec_key] = sec;
    j[nsec_key] = nsec;
}

ojson time_pair_object(const char* cls, const TimePair& p) {
    ojson j;
    j["class"] = cls;
    j["device"] = p.device;
    put_sec_nsec(j, "real_sec", "real_nsec", hal::to_ns(p.real));
    put_sec_nsec(j, "clock_sec", "clock_nsec", hal::to_ns(p.clock));
    j["precision"] = p.precision;
    return j;
}

ojson clock_object(const std::string& device, const engine::ClockMapping& m) {
    ojson j;
    j["class"] = "CLOCK";
    j["device"] = device;
    j["quality"] = engine::to_string(m.quality);
    j["offset_ns"] = m.offset_ns;
    put_finite(j, "frac_ns", m.frac_ns);
    put_finite(j, "rate_ppb", m.rate_ppb);
    put_finite(j, "sigma_ns", m.sigma_ns);
    put_finite(j, "sigma_rate_ppb", m.sigma_rate_ppb);
    j["t_ref_mono_ns"] = hal::to_ns(m.t_ref);
    j["t_ref_utc"] = format_utc(m.to_utc(m.t_ref));
    return j;
}

ojson counters_object(const std::vector<std::pair<std::string, std::uint64_t>>& counters) {
    ojson j = ojson::object();
    for (const auto& [name, value] : counters) j[name] = value;
    return j;
}

ojson counters_object(const hal::CounterList& counters) {
    ojson j = ojson::object();
    for (const auto& c : counters) j[std::string(c.name)] = c.value;
    return j;
}

}  // namespace

std::string format_utc(hal::UtcTime t) {
    const std::int64_t ns = hal::to_ns(t);
    // Floor division so times before 1970 still format correctly.
    std::int64_t secs = ns / hal::kNsPerSecond;
    std::int64_t rem = ns % hal::kNsPerSecond;
    if (rem < 0) {
        rem += hal::kNsPerSecond;
        --secs;
    }
    const auto tt = static_cast<std::time_t>(secs);
    std::tm tm{};
    if (gmtime_r(&tt, &tm) == nullptr) return "1970-01-01T00:00:00.000Z";
    char buf[64];
    std::snprintf(buf, sizeof buf, "%04d-%02d-%02dT%02d:%02d:%02d.%03dZ", tm.tm_year + 1900,
                  tm.tm_mon + 1, tm.tm_mday, tm.tm_hour, tm.tm_min, tm.tm_sec,
                  static_cast<int>(rem / 1'000'000));
    return buf;
}

std::string encode_version() {
    ojson j;
    j["class"] = "VERSION";
    j["release"] = kRelease;
    j["rev"] = SEAMPOS_REV;
    j["proto_major"] = kProtoMajor;
    j["proto_minor"] = kProtoMinor;
    return line(j);
}

std::string encode_devices(const std::vector<DeviceInfo>& devices) {
    ojson list = ojson::array();
    for (const auto& d : devices) {
        ojson dev;
        dev["class"] = "DEVICE";
        dev["path"] = d.path;
        dev["driver"] = d.driver;
        if (d.activated) dev["activated"] = format_utc(*d.activated);
        dev["flags"] = 1;  // gpsd SEEN_GPS
        dev["native"] = 0;
        list.push_back(std::move(dev));
    }
    ojson j;
    j["class"] = "DEVICES";
    j["devices"] = std::move(list);
    return line(j);
}

std::string encode_watch(const WatchState& s) {
    ojson j;
    j["class"] = "WATCH";
    j["enable"] = s.enable;
    j["json"] = s.json;
    j["nmea"] = s.nmea;
    j["raw"] = s.raw;
    j["scaled"] = s.scaled;
    j["timing"] = s.timing;
    j["split24"] = s.split24;
    j["pps"] = s.pps;
    if (s.apmap) j["apmap"] = true;
    if (s.device) j["device"] = *s.device;
    return line(j);
}

std::string encode_tpv(const engine::Fix& fix, std::optional<double> ept_s) {
    return line(tpv_object(fix, ept_s));
}

std::string encode_poll(std::optional<hal::UtcTime> now, const std::vector<PublishedFix>& latest,
                        const std::vector<ClockStatus>& clocks, std::size_t active_devices) {
    ojson j;
    j["class"] = "POLL";
    if (now) j["time"] = format_utc(*now);
    j["active"] = active_devices;
    ojson tpv = ojson::array();
    for (const auto& f : latest) tpv.push_back(tpv_object(f.fix, f.ept_s));
    j["tpv"] = std::move(tpv);
    j["gst"] = ojson::array();
    j["sky"] = ojson::array();
    ojson clock = ojson::array();
    for (const auto& c : clocks) {
        if (c.mapping) clock.push_back(clock_object(c.device, *c.mapping));
    }
    j["clock"] = std::move(clock);
    return line(j);
}

std::string encode_toff(const TimePair& toff) { return line(time_pair_object("TOFF", toff)); }
std::string encode_pps(const TimePair& pps) { return line(time_pair_object("PPS", pps)); }

std::string encode_clock(const std::string& device, const engine::ClockMapping& mapping) {
    return line(clock_object(device, mapping));
}

int ntp_precision(double sigma_s) {
    if (!std::isfinite(sigma_s) || sigma_s <= 0.0) return -30;
    const double p = std::ceil(std::log2(sigma_s));
    return static_cast<int>(std::clamp(p, -30.0, 0.0));
}

double ept_seconds(const engine::ClockMapping& mapping, hal::MonoTime t) {
    constexpr double kTwoSided95 = 1.959963984540054;
    return kTwoSided95 * mapping.sigma_at_ns(t) * 1e-9;
}

std::string encode_status(const StatusSnapshot& s) {
    ojson sources = ojson::array();
    for (const auto& src : s.sources) {
        ojson o;
        o["name"] = src.name;
        o["fd_open"] = src.fd_open;
        o["finished"] = src.finished;
        o["counters"] = counters_object(src.counters);
        sources.push_back(std::move(o));
    }
    ojson j;
    ojson clocks = ojson::array();
    for (const auto& c : s.clocks) {
        ojson o;
        if (c.mapping) {
            o = clock_object(c.device, *c.mapping);
            o.erase("class");
        } else {
            o["device"] = c.device;
            o["quality"] = "none";
        }
        o["counters"] = counters_object(engine::list_counters(c.counters));
        clocks.push_back(std::move(o));
    }
    j["class"] = "STATUS";
    j["release"] = kRelease;
    j["uptime_s"] = s.uptime_s;
    j["sources"] = std::move(sources);
    j["engine"] = counters_object(s.engine);
    j["clients"] = {{"connected", s.clients.connected},
                    {"accepted", s.clients.accepted},
                    {"dropped_stalled", s.clients.dropped_stalled},
                    {"dropped_garbage", s.clients.dropped_garbage},
                    {"bad_requests", s.clients.bad_requests}};
    j["listeners"] = s.listeners;
    j["clocks"] = std::move(clocks);
    j["wifi"] = counters_object(s.wifi);
    j["ftm"] = counters_object(s.ftm);
    if (s.ap_map) {
        const ApMapStatus& m = *s.ap_map;
        ojson o;
        o["file"] = m.file;
        o["state"] = m.state;
        o["entries"] = m.entries;
        o["last_revision"] = m.last_revision;
        o["counters"] = counters_object(m.counters);
        if (!m.last_error.empty()) o["last_error"] = m.last_error;
        j["ap_map"] = std::move(o);
    }
    return line(j);
}

std::string encode_error(std::string_view message) {
    ojson j;
    j["class"] = "ERROR";
    j["message"] = message;
    return line(j);
}

}  // namespace seampos::daemon::protocol
