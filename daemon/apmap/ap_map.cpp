#include "daemon/apmap/ap_map.hpp"

#include <time.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace seampos::daemon {

namespace {

using ojson = nlohmann::ordered_json;

bool all_finite(const auto& rows) {
    for (const auto& row : rows) {
        for (const double v : row) {
            if (!std::isfinite(v)) return false;
        }
    }
    return true;
}

// Sockets carry JSON text: invalid UTF-8 in an SSID becomes U+FFFD here (and the
// exact bytes go out as ssid_hex), so dumping the object can never throw.
std::string utf8_or_replaced(const std::string& raw, bool& was_valid) {
    const ojson as_string = raw;
    const std::string quoted = as_string.dump(-1, ' ', false, ojson::error_handler_t::replace);
    std::string replaced = ojson::parse(quoted).get<std::string>();
    was_valid = replaced == raw;
    return replaced;
}

std::string hex_of(std::string_view bytes) {
    std::string out;
    out.reserve(bytes.size() * 2);
    for (const char c : bytes) {
        char b[3];
        std::snprintf(b, sizeof b, "%02x", static_cast<unsigned>(static_cast<unsigned char>(c)));
        out += b;
    }
    return out;
}

// ISO 8601 UTC with nanoseconds, the form gpsd's "time" fields take (more digits).
std::string iso_utc_ns(std::int64_t utc_ns) {
    std::int64_t sec = utc_ns / 1'000'000'000;
    std::int64_t ns = utc_ns % 1'000'000'000;
    if (ns < 0) {
        ns += 1'000'000'000;
        --sec;
    }
    const time_t t = static_cast<time_t>(sec);
    tm parts{};
    gmtime_r(&t, &parts);
    char buf[64];
    std::snprintf(buf, sizeof buf, "%04d-%02d-%02dT%02d:%02d:%02d.%09lldZ", parts.tm_year + 1900,
                  parts.tm_mon + 1, parts.tm_mday, parts.tm_hour, parts.tm_min, parts.tm_sec,
                  static_cast<long long>(ns));
    return buf;
}

template <std::size_t N>
ojson matrix_json(const std::array<std::array<double, N>, N>& m) {
    ojson rows = ojson::array();
    for (const auto& row : m) {
        ojson r = ojson::array();
        for (const double v : row) r.push_back(v);
        rows.push_back(std::move(r));
    }
    return rows;
}

ojson position_json(const ApPosition& p) {
    ojson j;
    j["east_m"] = p.east_m;
    j["north_m"] = p.north_m;
    j["up_m"] = p.up_m;
    j["lat"] = p.lat_deg;
    j["lon"] = p.lon_deg;
    j["altHAE"] = p.h_m;
    j["cov_enu_m2"] = matrix_json(p.cov_enu_m2);
    return j;
}

ojson clock_json(const ApClock& c) {
    ojson j;
    j["ref"] = iso_utc_ns(c.ref_utc_ns);
    j["ref_utc_ns"] = c.ref_utc_ns;
    j["offset_ns"] = c.offset_ns;
    j["offset_frac_ns"] = c.offset_frac_ns;
    j["drift_ppb"] = c.drift_ppb;
    j["cov_ns_ppb"] = matrix_json(c.cov_ns_ppb);
    j["includes_propagation"] = c.includes_propagation;
    return j;
}

}  // namespace

std::optional<std::string> validate_entry(const ApMapEntry& e) {
    if (!std::isfinite(e.hdop) || e.hdop < 0.0) return "hdop is not a finite value >= 0";
    if (const auto& p = e.position) {
        const std::array<std::array<double, 6>, 1> v{{{p->east_m, p->north_m, p->up_m, p->lat_deg,
                                                       p->lon_deg, p->h_m}}};
        if (!all_finite(v) || !all_finite(p->cov_enu_m2)) return "position has a non-finite value";
        if (std::abs(p->lat_deg) > 90.0 || std::abs(p->lon_deg) > 180.0) return "latitude/longitude out of range";
    }
    if (const auto& c = e.clock) {
        if (!std::isfinite(c->offset_frac_ns) || !std::isfinite(c->drift_ppb) ||
            !all_finite(c->cov_ns_ppb)) {
            return "clock has a non-finite value";
        }
    }
    // The revision travels as a SQLite INTEGER (signed 64-bit).
    if (e.revision > static_cast<std::uint64_t>(INT64_MAX)) return "revision does not fit in int64";
    for (const auto& d : e.devices) {
        if (d.empty()) return "empty device id";
    }
    return std::nullopt;
}

ojson encode_ap(const ApMapEntry& e) {
    ojson j;
    j["bssid"] = hal::to_string(e.bssid);
    bool valid_utf8 = true;
    j["ssid"] = utf8_or_replaced(e.ssid, valid_utf8);
    if (!valid_utf8) j["ssid_hex"] = hex_of(e.ssid);
    j["revision"] = e.revision;
    j["updated"] = iso_utc_ns(e.updated_utc_ns);
    j["updated_utc_ns"] = e.updated_utc_ns;
    if (e.position) j["position"] = position_json(*e.position);
    if (e.clock) j["clock"] = clock_json(*e.clock);
    j["hdop"] = e.hdop;
    j["references"] = e.reference_count;
    j["outliers"] = e.outlier_count;
    j["devices"] = e.devices;
    return j;
}

ojson encode_apmap(const std::vector<ApMapEntry>& entries) {
    std::vector<const ApMapEntry*> sorted;
    sorted.reserve(entries.size());
    for (const auto& e : entries) sorted.push_back(&e);
    std::sort(sorted.begin(), sorted.end(),
              [](const ApMapEntry* a, const ApMapEntry* b) { return a->bssid < b->bssid; });
    ojson j;
    j["class"] = "APMAP";
    j["aps"] = ojson::array();
    for (const ApMapEntry* e : sorted) j["aps"].push_back(encode_ap(*e));
    return j;
}

}  // namespace seampos::daemon
