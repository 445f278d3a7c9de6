// The bundled demo recording: one pedestrian device walking a loop around a block,
// with seeded GNSS errors and a drifting device clock (docs/recording-format.md,
// "The demo recording", documents the model). Same options, same bytes.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "drivers/replay/recording.hpp"

namespace seampos::tools {

struct DemoOptions {
    std::uint64_t seed = 2015;
    std::string device = "dev0";
    drivers::replay::GeoOrigin origin{51.99900, -0.98700, 146.0};  // Buckingham, UK
    double geoid_sep_m = 45.9;       // geoid above ellipsoid at the origin (reported in GGA)
    double block_east_m = 60.0;      // walked rectangle, centred on the origin
    double block_north_m = 40.0;
    double speed_mps = 1.4;
    double sigma_h_m = 1.5;          // 1-sigma per horizontal axis, as GST reports it
    double sigma_v_m = 3.0;
    double error_tau_s = 20.0;       // Gauss-Markov correlation time of the errors
    std::int64_t utc_start_ns = 1'710'496'800'000'000'000;  // 2024-03-15T10:00:00Z
    std::int64_t mono_start_ns = 12'345'678'901'234;        // device CLOCK_MONOTONIC then
    double clock_drift_ppm = 20.0;   // device clock runs fast by this much
    double latency_s = 0.080;        // first byte of an epoch after its UTC second
    int baud = 9600;                 // serial time of each sentence (10 bits per byte)
};

struct DemoRecording {
    struct Line {
        std::int64_t t_mono_ns;
        std::string bytes;
    };
    std::vector<Line> nmea;
    std::vector<std::int64_t> pps_mono_ns;  // sequence = index + 1
    std::vector<drivers::replay::TruthRow> truth;
};

// Ground truth position along the loop after walking `distance_m` (ENU, metres).
struct LoopPoint {
    double east_m;
    double north_m;
    double track_deg;
};
LoopPoint loop_point(const DemoOptions& o, double distance_m);

DemoRecording generate_demo(const DemoOptions& options);
// Writes the folder (recording.json, truth.csv, <device>/gnss.nmea, <device>/pps.csv).
void write_demo(const DemoRecording& demo, const DemoOptions& options,
                const std::filesystem::path& dir);

}  // namespace seampos::tools
