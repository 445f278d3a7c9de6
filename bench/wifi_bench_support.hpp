// Inputs shared by the WiFi cost benchmarks (bench_wifi_chain, Google Benchmark)
// and the callgrind probe (wifi_cost_probe): simulated beacon frames encoded
// with the simulator's own byte encoder (tools/sim/wifi_frame), the device's
// GNSS fixes and clock mapping, and the 8 x 16 AP solve of bench_waploc.
// Deterministic: every random draw comes from sim::make_rng(seed, stream, index).
// docs/benchmarks.md describes the geometry.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "engine/core/fix.hpp"
#include "engine/core/frame.hpp"
#include "engine/time/clock_mapper.hpp"
#include "engine/wifi/waploc.hpp"

namespace seampos::bench {

inline constexpr std::int64_t kUtc0Ns = 1'428'912'000'000'000'000;  // 2015-04-13T08:00:00Z
inline constexpr std::int64_t kMono0Ns = 5'000'000'000'000;         // the device's CLOCK_MONOTONIC at kUtc0Ns
inline const std::string kDevice = "sp1";

// One frame as a monitor interface delivers it, with its kernel receive time.
struct SimFrame {
    std::vector<std::uint8_t> bytes;   // radiotap + beacon MPDU + FCS
    std::int64_t t_rx_mono_ns = 0;     // kernel receive time (device CLOCK_MONOTONIC)
    std::int64_t t_rx_utc_ns = 0;      // true UTC receive time (first bit)
    std::size_t ap = 0;
};

struct WifiBenchScenario {
    std::size_t aps = 10;              // on a 60 m square's perimeter, 3 m high
    double beacon_interval_s = 0.1024; // per AP (100 TU)
    double duration_s = 120.0;
    std::uint64_t seed = 7;
    double walk_radius_m = 25.0;       // the device walks a circle at 1 m/s
    double rx_sigma_ns = 6.0;          // radiotap UTC timestamp error (thesis §3.2.3)
};

Eigen::Vector3d ap_position_m(const WifiBenchScenario& s, std::size_t ap);
Eigen::Vector3d device_position_m(const WifiBenchScenario& s, double t_s);

// Beacons of all APs in receive-time order. The AP clock runs (3 + ap) ppm fast
// from a per-AP TSF start; the radiotap timestamp is UTC ns (the thesis's
// GNSS-timed phone, as `seampos sim --error-model thesis` writes it).
std::vector<SimFrame> make_beacon_frames(const WifiBenchScenario& s);

// 1 Hz GNSS fixes of the device (1.5 m 1σ per axis, drawn from "bench-gnss").
std::vector<engine::Fix> make_gnss_fixes(const WifiBenchScenario& s, const engine::LocalFrame& frame);

// A PPS-quality mapping of the device's monotonic clock to UTC (20 ns 1σ).
engine::ClockMapping make_clock_mapping();
engine::LocalFrame make_local_frame();

// bench_waploc's BM_ApSolve input: 8 references x 16 pseudoranges, 6 ns noise.
engine::ApSolveInput make_solve_input(const engine::ApLocatorConfig& cfg);

}  // namespace seampos::bench
