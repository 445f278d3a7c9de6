// Engine cost per GNSS epoch: the covariance and the 95% error figures that
// every published fix carries, and a whole Engine::on_measurement step.
#include <benchmark/benchmark.h>

#include "engine/engine.hpp"
#include "engine/core/fix.hpp"

using namespace seampos;

static void BM_ErrorFigures(benchmark::State& state) {
    Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
    cov(0, 0) = 4.0;
    cov(1, 1) = 1.0;
    cov(0, 1) = cov(1, 0) = 0.5;
    cov(2, 2) = 9.0;
    for (auto _ : state) {
        benchmark::DoNotOptimize(engine::error_figures(cov));
        cov(0, 0) += 1e-9;  // keep the input from being hoisted
    }
    state.counters["fixes_per_s"] = benchmark::Counter(
        static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_ErrorFigures);

static void BM_EngineGnssEpoch(benchmark::State& state) {
    engine::Engine e({});
    hal::GnssFix g;
    g.device = "dev0";
    g.mode = hal::FixMode::Fix3D;
    g.lat_deg = 52.0;
    g.lon_deg = -1.0;
    g.alt_msl_m = 100.0;
    g.geoid_sep_m = 47.0;
    g.hdop = 1.1;
    std::int64_t t_ns = 0;
    for (auto _ : state) {
        g.t_rx = hal::mono_from_ns(t_ns += 1'000'000'000);
        *g.lat_deg += 1e-7;
        benchmark::DoNotOptimize(e.on_measurement(g));
    }
    state.counters["epochs_per_s"] = benchmark::Counter(
        static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_EngineGnssEpoch);

BENCHMARK_MAIN();
