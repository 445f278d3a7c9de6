#include "tools/demo.hpp"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <numbers>
#include <random>

#include <GeographicLib/LocalCartesian.hpp>

#include "tools/nmea_writer.hpp"

namespace seampos::tools {

namespace {

// std::normal_distribution differs between standard libraries; the demo must not,
// so normals come from Box-Muller on mt19937_64, whose output the standard fixes.
class Normal {
public:
    explicit Normal(std::uint64_t seed) : rng_(seed) {}
    double operator()() {
        const double u1 = (static_cast<double>(rng_() >> 11) + 1.0) * 0x1.0p-53;  // (0, 1]
        const double u2 = static_cast<double>(rng_() >> 11) * 0x1.0p-53;
        return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
    }

private:
    std::mt19937_64 rng_;
};

// First-order Gauss-Markov: stationary 1-sigma `sigma`, correlation time `tau`.
struct GaussMarkov {
    double sigma;
    double a;  // exp(-dt/tau)
    double x = 0.0;
    void start(Normal& n) { x = sigma * n(); }
    double step(Normal& n) {
        x = a * x + sigma * std::sqrt(1.0 - a * a) * n();
        return x;
    }
};

std::int64_t mono_of(const DemoOptions& o, std::int64_t utc_ns) {
    const std::int64_t dt = utc_ns - o.utc_start_ns;
    return o.mono_start_ns + dt + std::llround(static_cast<double>(dt) * o.clock_drift_ppm * 1e-6);
}

const std::vector<nmea::SkySat>& sky() {
    static const std::vector<nmea::SkySat> sats{
        {2, 64, 112, 44}, {5, 41, 287, 41}, {7, 22, 45, 36},  {9, 73, 201, 46}, {13, 15, 330, 31},
        {16, 35, 160, 40}, {20, 52, 250, 43}, {26, 9, 80, 28}, {29, 28, 12, 38}, {31, 47, 308, 42}};
    return sats;
}

}  // namespace

LoopPoint loop_point(const DemoOptions& o, double distance_m) {
    const double w = o.block_east_m;
    const double h = o.block_north_m;
    double s = std::fmod(distance_m, 2.0 * (w + h));
    const double x0 = -w / 2.0;
    const double y0 = -h / 2.0;
    // Anticlockwise from the south-west corner: east, north, west, south.
    if (s < w) return {x0 + s, y0, 90.0};
    s -= w;
    if (s < h) return {x0 + w, y0 + s, 0.0};
    s -= h;
    if (s < w) return {x0 + w - s, y0 + h, 270.0};
    s -= w;
    return {x0, y0 + h - s, 180.0};
}

DemoRecording generate_demo(const DemoOptions& o) {
    DemoRecording out;
    Normal normal(o.seed);
    const double a = std::exp(-1.0 / o.error_tau_s);
    GaussMarkov err_e{o.sigma_h_m, a}, err_n{o.sigma_h_m, a}, err_u{o.sigma_v_m, a};
    err_e.start(normal);
    err_n.start(normal);
    err_u.start(normal);
    const GeographicLib::LocalCartesian frame(o.origin.lat_deg, o.origin.lon_deg, o.origin.h_m);
    const double perimeter_m = 2.0 * (o.block_east_m + o.block_north_m);
    const int epochs = static_cast<int>(std::ceil(perimeter_m / o.speed_mps)) + 1;
    const std::vector<int> used{2, 5, 7, 9, 16, 20, 29, 31};
    const double ns_per_byte = 10.0 * 1e9 / o.baud;
    for (int k = 0; k < epochs; ++k) {
        const std::int64_t utc = o.utc_start_ns + static_cast<std::int64_t>(k) * hal::kNsPerSecond;
        const LoopPoint truth = loop_point(o, o.speed_mps * k);
        out.truth.push_back({hal::utc_from_ns(utc), o.device, truth.east_m, truth.north_m, 0.0});
        out.pps_mono_ns.push_back(mono_of(o, utc));
        const double e = truth.east_m + (k == 0 ? err_e.x : err_e.step(normal));
        const double n = truth.north_m + (k == 0 ? err_n.x : err_n.step(normal));
        const double u = k == 0 ? err_u.x : err_u.step(normal);
        nmea::Position p;
        p.utc_ns = utc;
        double h = 0.0;
        frame.Reverse(e, n, u, p.lat_deg, p.lon_deg, h);
        p.alt_msl_m = h - o.geoid_sep_m;
        p.geoid_sep_m = o.geoid_sep_m;
        p.speed_mps = o.speed_mps;
        p.track_deg = truth.track_deg;
        p.sats_used = static_cast<int>(used.size());
        p.hdop = 0.9;
        std::vector<std::string> sentences{nmea::gga("GP", p), nmea::gsa("GP", used, 1.7, 0.9, 1.4)};
        if (k % 5 == 0) {
            for (auto& s : nmea::gsv("GP", sky())) sentences.push_back(std::move(s));
        }
        sentences.push_back(nmea::rmc("GP", p));
        sentences.push_back(nmea::gst("GP", utc, {2.0, o.sigma_h_m, o.sigma_h_m, 0.0, o.sigma_h_m,
                                                   o.sigma_h_m, o.sigma_v_m}));
        // Each line is received when its LF arrives over the serial link.
        double bytes_sent = 0.0;
        const double first_byte_ns = o.latency_s * 1e9;
        for (auto& s : sentences) {
            bytes_sent += static_cast<double>(s.size() + 2);
            const auto t = utc + std::llround(first_byte_ns + bytes_sent * ns_per_byte);
            out.nmea.push_back({mono_of(o, t), std::move(s)});
        }
    }
    return out;
}

void write_demo(const DemoRecording& demo, const DemoOptions& o, const std::filesystem::path& dir) {
    drivers::replay::RecordingWriter writer(dir, "seampos_make_demo");
    writer.set_origin(o.origin);
    writer.add_device(o.device);
    // Interleaved by time, as a live recorder would have written them.
    std::size_t i = 0;
    std::size_t j = 0;
    while (i < demo.nmea.size() || j < demo.pps_mono_ns.size()) {
        if (j < demo.pps_mono_ns.size() && (i == demo.nmea.size() || demo.pps_mono_ns[j] < demo.nmea[i].t_mono_ns)) {
            const std::string row = std::to_string(demo.pps_mono_ns[j]) + "," + std::to_string(j + 1);
            writer.on_raw(o.device, drivers::replay::kPpsFile, hal::mono_from_ns(demo.pps_mono_ns[j]), row);
            ++j;
        } else {
            writer.on_raw(o.device, drivers::replay::kNmeaFile, hal::mono_from_ns(demo.nmea[i].t_mono_ns),
                          demo.nmea[i].bytes);
            ++i;
        }
    }
    writer.flush();
    std::ofstream truth(dir / "truth.csv", std::ios::binary | std::ios::trunc);
    truth << drivers::replay::kTruthHeader << "\n";
    for (const auto& r : demo.truth) {
        char buf[160];
        std::snprintf(buf, sizeof buf, "%lld,%s,%.3f,%.3f,%.3f\n", static_cast<long long>(hal::to_ns(r.t)),
                      r.device.c_str(), r.east_m, r.north_m, r.up_m);
        truth << buf;
    }
    if (!truth) throw drivers::replay::RecordingError((dir / "truth.csv").string() + ": cannot write");
    writer.set_truth_file("truth.csv");
}

}  // namespace seampos::tools
