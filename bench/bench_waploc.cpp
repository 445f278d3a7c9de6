// ns per beacon (engine/sync update) and per AP solve (engine/waploc) — issue #5.
#include <benchmark/benchmark.h>

#include <cmath>
#include <random>

#include "engine/wifi/sync.hpp"
#include "engine/wifi/waploc.hpp"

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
        b.t_tx_ap = hal::ap_tsf_from_ns(t - kThetaNs - (t - kUtc0Ns) / 166'667);  // 6 ppm
        benchmark::DoNotOptimize(sync.on_beacon(b));
    }
}
BENCHMARK(BM_SyncBeacon);

// Pseudoranges to an AP at (12, -7) from places round it, every 0.1 s:
// 6 ns timing noise, the AP clock 9 µs/s off.
class BeaconsHeard {
public:
    engine::ApObservation at(const Eigen::Vector3d& rx_m) {
        engine::ApObservation o;
        o.device = "sp1";
        const std::int64_t tn = kUtc0Ns + std::llround(t_s_ * 1e9);
        o.t_tx_ap = hal::ap_tsf_from_ns(tn - kThetaNs - std::llround(9000.0 * t_s_));
        const double tof_ns = (rx_m - ap_m_).norm() / engine::kSpeedOfLightMps * 1e9;
        o.t_rx_utc = hal::utc_from_ns(tn + std::llround(tof_ns + noise_ns_(rng_)));
        o.t_rx_sigma_ns = 6.0;
        o.rx_enu_m = rx_m;
        t_s_ += 0.1;
        return o;
    }
    // A full window: max_references places on a 30 m circle, 16 pseudoranges each, solved.
    engine::ApLocator circle(const engine::ApLocatorConfig& cfg) {
        engine::ApLocator loc(cfg);
        const double n = static_cast<double>(cfg.max_references);
        for (std::size_t i = 0; i < cfg.max_references; ++i) {
            const double a = 2.0 * 3.14159265358979 * static_cast<double>(i) / n;
            const Eigen::Vector3d p(30.0 * std::cos(a), 30.0 * std::sin(a), 1.5);
            for (int k = 0; k < 16; ++k) loc.add_deferred(at(p));
        }
        loc.solve_pending();
        return loc;
    }

private:
    std::mt19937_64 rng_{1};
    std::normal_distribution<double> noise_ns_{0.0, 6.0};
    Eigen::Vector3d ap_m_{12.0, -7.0, 1.5};
    double t_s_ = 0.0;
};

engine::ApLocatorConfig with_references(const benchmark::State& state) {
    engine::ApLocatorConfig cfg;
    cfg.max_references = static_cast<std::size_t>(state.range(0));
    return cfg;
}

// One solve of a window of range(0) references × 16 pseudoranges (8: 128 rows), robust loss.
void BM_ApSolve(benchmark::State& state) {
    const engine::ApLocatorConfig cfg = with_references(state);
    BeaconsHeard heard;
    const engine::ApLocator loc = heard.circle(cfg);
    engine::ApSolveInput in;
    in.references = loc.references();
    in.t0_utc = loc.solution().t0_utc;
    in.anchor_ns = loc.solution().bias_anchor_ns;
    for (auto _ : state) benchmark::DoNotOptimize(engine::solve_ap(in, cfg));
}
BENCHMARK(BM_ApSolve)->Arg(8)->Arg(16)->Arg(32)->Unit(benchmark::kMicrosecond);

// Dynamic replacement's cost: with the set full (range(0) references on a
// circle, solved), a fix at a new place is offered. add_deferred does not
// solve, so this is the choice alone: the position bound once per possible
// swap plus once for the current set (ApLocator::bound_replacement).
void BM_ApReferenceOffer(benchmark::State& state) {
    BeaconsHeard heard;
    const engine::ApLocator full = heard.circle(with_references(state));
    const engine::ApObservation offer = heard.at(Eigen::Vector3d(-3.0, 41.0, 1.5));
    for (auto _ : state) {
        state.PauseTiming();
        engine::ApLocator loc = full;
        state.ResumeTiming();
        benchmark::DoNotOptimize(loc.add_deferred(offer));
    }
    // The figure means something only if the offer reached the choice (set full, solved).
    engine::ApLocator probe = full;
    probe.add_deferred(offer);
    const auto choices = [](const engine::ApLocator& l) {
        return l.counters().references_replaced + l.counters().references_declined;
    };
    if (!full.solution().valid || choices(probe) != choices(full) + 1) {
        state.SkipWithError("the offer did not reach dynamic replacement");
    }
}
BENCHMARK(BM_ApReferenceOffer)->Arg(8)->Arg(16)->Arg(32)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
