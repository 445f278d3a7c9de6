// ns per beacon (engine/sync update) and per AP solve (engine/waploc) — issue #5.
#include <benchmark/benchmark.h>

#include <cmath>
#include <random>

#include "engine/sync.hpp"
#include "engine/waploc.hpp"

namespace {

using namespace seampos;

constexpr std::int64_t kUtc0Ns = 1'428'912'000'000'000'000;
constexpr std::int64_t kThetaNs = 1'427'000'000'987'654'321;

void BM_SyncBeacon(benchmark::State& state) {
    engine::ApClockSync sync;
    std::int64_t t = kUtc0Ns;
    engine::BeaconTiming b;
    b.t_rx_sigma_ns = 6.0;
    b.range_m = 20.0;
    b.range_sigma_m = 1.0;
    for (auto _ : state) {
        t += 102'400'000;
        b.t_rx_utc = hal::utc_from_ns(t + 67);
        b.t_tx_ap_ns = t - kThetaNs - (t - kUtc0Ns) / 166'667;  // 6 ppm
        benchmark::DoNotOptimize(sync.on_beacon(b));
    }
}
BENCHMARK(BM_SyncBeacon);

// One solve of a window of 8 references × 16 pseudoranges (128 rows), robust loss.
void BM_ApSolve(benchmark::State& state) {
    engine::ApLocatorConfig cfg;
    engine::ApLocator loc(cfg);
    std::mt19937_64 rng(1);
    std::normal_distribution<double> n(0.0, 6.0);
    const Eigen::Vector3d ap(12.0, -7.0, 1.5);
    double t = 0.0;
    for (int i = 0; i < 8; ++i) {
        const double a = 2.0 * 3.14159265358979 * i / 8.0;
        const Eigen::Vector3d p(30.0 * std::cos(a), 30.0 * std::sin(a), 1.5);
        for (int k = 0; k < 16; ++k, t += 0.1) {
            engine::ApObservation o;
            o.device = "sp1";
            const std::int64_t tn = kUtc0Ns + std::llround(t * 1e9);
            o.t_tx_ap_ns = tn - kThetaNs - std::llround(9000.0 * t);
            o.t_rx_utc = hal::utc_from_ns(tn + std::llround((p - ap).norm() / engine::kSpeedOfLightMps * 1e9 + n(rng)));
            o.t_rx_sigma_ns = 6.0;
            o.rx_enu_m = p;
            loc.add(o);
        }
    }
    engine::ApSolveInput in;
    in.references = loc.references();
    in.t0_utc = loc.solution().t0_utc;
    in.anchor_ns = loc.solution().bias_anchor_ns;
    for (auto _ : state) benchmark::DoNotOptimize(engine::solve_ap(in, cfg));
}
BENCHMARK(BM_ApSolve);

}  // namespace

BENCHMARK_MAIN();
