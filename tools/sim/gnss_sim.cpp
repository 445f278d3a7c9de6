// GNSS receiver simulation: sky, per-satellite Gauss-Markov pseudorange errors,
// least-squares position error, NMEA on a serial line, PPS edges.
// docs/simulator.md ("GNSS model") documents every rule and constant here.
#include "tools/sim/gnss_sim.hpp"

#include <cmath>
#include <fstream>

#include <GeographicLib/LocalCartesian.hpp>

#include "tools/nmea_writer.hpp"
#include "tools/sim/core_gnss.hpp"
#include "tools/sim/core_random.hpp"
#include "tools/sim/core_toml.hpp"
#include "tools/sim/scenario_parse.hpp"

namespace seampos::sim {

namespace {

constexpr double kNsPerS = 1e9;

struct Output {
    std::string nmea;
    std::string pps;
    std::uint64_t nmea_lines = 0;
    std::uint64_t pps_rows = 0;
};

// Lines leave the receiver back to back from `latency` after the epoch; each is
// received (and timestamped) when its LF has crossed the serial line.
void send_epoch(const World& w, std::size_t dev, std::int64_t t_epoch_ns, const std::vector<std::string>& lines,
                const GnssSpec& spec, Output& out) {
    const double ns_per_byte = 10.0 * kNsPerS / spec.baud;  // 8N1: 10 bits a byte
    double bytes = 0.0;
    for (const auto& s : lines) {
        bytes += static_cast<double>(s.size() + 2);  // with CR LF
        const std::int64_t t = t_epoch_ns + std::llround(spec.latency_s * kNsPerS + bytes * ns_per_byte);
        out.nmea += std::to_string(w.mono_ns(dev, t));
        out.nmea += ' ';
        out.nmea += s;
        out.nmea += '\n';
        ++out.nmea_lines;
    }
}

std::vector<std::string> no_fix_sentences(std::int64_t utc_ns) {
    const std::string t = tools::nmea::time_field(utc_ns);
    return {tools::nmea::sentence("GPGGA," + t + ",,,,,0,00,99.99,,M,,M,,"),
            tools::nmea::sentence("GPGSA,A,1,,,,,,,,,,,,,99.99,99.99,99.99"),
            tools::nmea::sentence("GPRMC," + t + ",V,,,,,,," + tools::nmea::date_field(utc_ns) + ",,,N")};
}

std::vector<std::string> fix_sentences(const GnssEpochError& e, const Sky& sky, double t_s, const DeviceState& truth,
                                       std::int64_t utc_ns, const GnssSpec& spec, bool with_gsv,
                                       const GeographicLib::LocalCartesian& frame) {
    namespace nmea = tools::nmea;
    const Eigen::Vector3d p = truth.position_m + e.position_error_m;
    nmea::Position pos;
    pos.utc_ns = utc_ns;
    double h = 0.0;
    frame.Reverse(p.x(), p.y(), p.z(), pos.lat_deg, pos.lon_deg, h);
    pos.alt_msl_m = h - spec.geoid_sep_m;
    pos.geoid_sep_m = spec.geoid_sep_m;
    pos.speed_mps = truth.velocity_mps.norm();
    pos.track_deg = std::fmod(450.0 - truth.heading_rad * 180.0 / std::numbers::pi, 360.0);
    pos.sats_used = static_cast<int>(sky.size());
    pos.hdop = e.hdop;
    std::vector<std::string> out{nmea::gga("GP", pos), nmea::gsa("GP", sky.prns(), e.pdop, e.hdop, e.vdop)};
    if (with_gsv) {
        for (auto& s : nmea::gsv("GP", sky.nmea_view(t_s))) out.push_back(std::move(s));
    }
    out.push_back(nmea::rmc("GP", pos));
    out.push_back(nmea::gst("GP", utc_ns, e.sigmas));
    return out;
}

StreamWritten write_file(const std::filesystem::path& file, const std::string& text, std::uint64_t records) {
    std::ofstream f(file, std::ios::binary | std::ios::trunc);
    f << text;
    if (!f) throw std::runtime_error(file.string() + ": cannot write");
    return {file.filename().string(), records, text.size()};
}

}  // namespace

GnssSimulator::GnssSimulator(const World& world, ErrorModel model) : world_(world), model_(model) {}

std::vector<StreamWritten> GnssSimulator::write_device(std::size_t device, const std::filesystem::path& device_dir) {
    const Scenario& sc = world_.scenario();
    const GnssSpec& spec = sc.gnss;
    const Sky sky(spec, world_.seed());
    GnssErrorProcess errors(spec, world_.seed(), device);
    Rng jitter = make_rng(world_.seed(), "pps", device);
    const GeographicLib::LocalCartesian frame(sc.origin.lat_deg, sc.origin.lon_deg, sc.origin.h_m);
    const auto period_ns = static_cast<std::int64_t>(std::llround(kNsPerS / spec.rate_hz));
    // Receivers put epochs on whole multiples of their period in UTC.
    const std::int64_t first_utc = (sc.utc_start_ns + period_ns - 1) / period_ns * period_ns;
    Output out{{}, std::string(drivers::replay::kPpsHeader) + "\n", 0, 0};
    for (std::int64_t utc = first_utc; utc - sc.utc_start_ns <= world_.duration_ns(); utc += period_ns) {
        const std::int64_t t = utc - sc.utc_start_ns;
        const DeviceState truth = world_.state(device, t);
        const GnssZoneModel zone = zone_model(world_, model_, truth);
        const GnssEpochError e = errors.step(sky, static_cast<double>(t) / kNsPerS, zone);
        const bool whole_second = utc % 1'000'000'000 == 0;
        if (!zone.available) {
            send_epoch(world_, device, t, no_fix_sentences(utc), spec, out);
            continue;
        }
        if (whole_second) {
            // PPS needs a fix; the edge lands on the UTC second, with the kernel's timestamp jitter.
            const auto edge = world_.mono_ns(device, t) + std::llround(standard_normal(jitter) * spec.pps_jitter_ns);
            out.pps += std::to_string(edge) + "," + std::to_string(++out.pps_rows) + "\n";
        }
        send_epoch(world_, device, t,
                   fix_sentences(e, sky, static_cast<double>(t) / kNsPerS, truth, utc, spec, whole_second, frame),
                   spec, out);
    }
    return {write_file(device_dir / drivers::replay::kNmeaFile, out.nmea, out.nmea_lines),
            write_file(device_dir / drivers::replay::kPpsFile, out.pps, out.pps_rows)};
}

GnssSpec parse_gnss_spec(const toml::table* table, const std::string& where) {
    GnssSpec g;
    g.zones["outdoor"] = GnssZoneModel{};
    if (table == nullptr) return g;
    TomlReader r(*table, where, "gnss");
    r.boolean("enabled", g.enabled);
    r.number("rate_hz", g.rate_hz, 0.1, 10.0);
    r.integer("satellites", g.satellites, 4, 12);
    r.number("mask_deg", g.mask_deg, 0.0, 60.0);
    r.number("sky_drift_deg_per_min", g.sky_drift_deg_per_min, 0.0, 10.0);
    r.number("latency_s", g.latency_s, 0.0, 0.9);
    r.integer("baud", g.baud, 1200, 921600);
    r.number("pps_jitter_ns", g.pps_jitter_ns, 0.0, 1e6);
    r.number("geoid_sep_m", g.geoid_sep_m, -200.0, 200.0);
    r.number("realistic_uere_factor", g.realistic_uere_factor, 0.1, 100.0);
    r.number("near_wall_extra_uere_m", g.near_wall_extra_uere_m, 0.0, 1000.0);
    r.number("near_wall_m", g.near_wall_m, 0.1, 10000.0);
    if (const auto* zones = r.table("zone")) {
        for (auto&& [name, node] : *zones) {
            if (!node.is_table()) r.fail("zone." + std::string(name.str()), "expected a table");
            TomlReader rz(*node.as_table(), where, "gnss.zone." + std::string(name.str()));
            GnssZoneModel z;
            rz.boolean("available", z.available);
            rz.number("uere_m", z.uere_m, 0.0, 1000.0);
            rz.number("tau_s", z.tau_s, 0.01, 1e6);
            rz.finish();
            g.zones[std::string(name.str())] = z;
        }
    }
    r.finish();
    // One epoch's sentences (about 600 bytes with GSV) must fit in the epoch at this baud.
    if (g.baud / 10.0 / g.rate_hz < 700.0) r.fail("baud", "too slow for rate_hz: an epoch's NMEA would not fit");
    return g;
}

}  // namespace seampos::sim
