// Instruction counts of the WiFi path under callgrind (bench/callgrind_wifi.sh):
//   part "beacons": N beacons through decode_monitor_frame → timing → ApClockSync
//   part "solves":  M calls of solve_ap on bench_waploc's 8 x 16 window
//   part "chain":   K beacons through engine::WifiChain::on_beacon (+ 1 Hz fixes)
// Run with --instr-atstart=no: set-up (frame encoding, warm-up) is not counted;
// each part is one CALLGRIND_DUMP_STATS_AT dump. Outside valgrind the macros do
// nothing and the probe just prints what it did (the script reads both).
//   wifi_cost_probe [N beacons] [M solves] [K chain beacons]
#include <valgrind/callgrind.h>

#include <cstdio>
#include <cstdlib>
#include <optional>
#include <string>

#include "bench/wifi_bench_support.hpp"
#include "drivers/wifi/monitor_frame.hpp"
#include "engine/wifi/sync.hpp"
#include "engine/wifi/chain.hpp"

namespace {

using namespace seampos;

std::size_t arg_or(int argc, char** argv, int i, std::size_t fallback) {
    return argc > i ? static_cast<std::size_t>(std::strtoull(argv[i], nullptr, 10)) : fallback;
}

// Decode + timing + sync of frames[0, n); returns the number of Updated outcomes.
std::uint64_t run_beacons(const std::vector<bench::SimFrame>& frames, std::size_t n,
                          const engine::ClockMapping& mapping, drivers::wifi::FrameCounters& counters) {
    engine::ApClockSync sync;
    std::uint64_t updated = 0;
    for (std::size_t i = 0; i < n; ++i) {
        const auto& f = frames[i % frames.size()];
        const auto b = drivers::wifi::decode_monitor_frame(f.bytes, hal::mono_from_ns(f.t_rx_mono_ns),
                                                           bench::kDevice, counters);
        if (!b) continue;
        auto t = engine::beacon_timing(*b, mapping);
        if (!t) continue;
        if (b->rx_timestamp) {  // a GNSS-timed radio: its UTC timestamp, accuracy as 1σ
            t->t_rx_utc = hal::utc_from_ns(b->rx_timestamp->value_ns);
            t->t_rx_sigma_ns = b->rx_timestamp->accuracy ? static_cast<double>(*b->rx_timestamp->accuracy) : 100.0;
        }
        updated += sync.on_beacon(*t) == engine::SyncOutcome::Updated ? 1 : 0;
    }
    return updated;
}

double run_solves(const engine::ApSolveInput& in, const engine::ApLocatorConfig& cfg, std::size_t m) {
    double sum = 0.0;
    for (std::size_t i = 0; i < m; ++i) sum += engine::solve_ap(in, cfg).ap_enu_m.x();
    return sum;
}

struct ChainResult {
    std::uint64_t beacons = 0;
    std::uint64_t wifi_fixes = 0;
    std::size_t located = 0;
};

ChainResult run_chain(const std::vector<bench::SimFrame>& frames, const std::vector<engine::Fix>& fixes,
                      std::size_t k, const engine::LocalFrame& frame) {
    engine::WifiChain chain;
    const std::optional<engine::ClockMapping> mapping = bench::make_clock_mapping();
    const std::optional<engine::LocalFrame> frame_opt = frame;
    drivers::wifi::FrameCounters counters;
    ChainResult r;
    std::size_t next_fix = 0;
    for (std::size_t i = 0; i < k && i < frames.size(); ++i) {
        const auto& f = frames[i];
        while (next_fix < fixes.size() && hal::to_ns(fixes[next_fix].t_mono) <= f.t_rx_mono_ns) {
            chain.on_gnss_fix(fixes[next_fix++], frame);
        }
        const auto b = drivers::wifi::decode_monitor_frame(f.bytes, hal::mono_from_ns(f.t_rx_mono_ns),
                                                           bench::kDevice, counters);
        if (!b) continue;
        ++r.beacons;
        r.wifi_fixes += chain.on_beacon(*b, mapping, frame_opt).fix ? 1 : 0;
    }
    for (const auto& [bssid, rec] : chain.aps()) r.located += rec.location.valid ? 1 : 0;
    return r;
}

}  // namespace

int main(int argc, char** argv) {
    const std::size_t n = arg_or(argc, argv, 1, 2000);
    const std::size_t m = arg_or(argc, argv, 2, 50);
    const std::size_t k = arg_or(argc, argv, 3, 2000);

    bench::WifiBenchScenario one;
    one.aps = 1;
    one.duration_s = 0.1024 * static_cast<double>(n + 10);
    const auto frames = bench::make_beacon_frames(one);
    const auto mapping = bench::make_clock_mapping();
    drivers::wifi::FrameCounters counters;
    const engine::ApLocatorConfig cfg;
    const auto solve_in = bench::make_solve_input(cfg);
    bench::WifiBenchScenario ten;  // 10 APs, 120 s: 11 720 beacons
    const auto chain_frames = bench::make_beacon_frames(ten);
    const engine::LocalFrame frame = bench::make_local_frame();
    const auto fixes = bench::make_gnss_fixes(ten, frame);
    // Warm-up outside the counted parts: first-call costs (lazy binding, statics).
    run_beacons(frames, 20, mapping, counters);
    run_solves(solve_in, cfg, 1);
    if (k > 0) run_chain(chain_frames, fixes, 50, frame);

    CALLGRIND_START_INSTRUMENTATION;
    const std::uint64_t updated = run_beacons(frames, n, mapping, counters);
    CALLGRIND_STOP_INSTRUMENTATION;
    CALLGRIND_DUMP_STATS_AT("beacons");
    CALLGRIND_START_INSTRUMENTATION;
    const double sum = run_solves(solve_in, cfg, m);
    CALLGRIND_STOP_INSTRUMENTATION;
    CALLGRIND_DUMP_STATS_AT("solves");
    CALLGRIND_START_INSTRUMENTATION;
    const ChainResult chain = k > 0 ? run_chain(chain_frames, fixes, k, frame) : ChainResult{};
    CALLGRIND_STOP_INSTRUMENTATION;
    CALLGRIND_DUMP_STATS_AT("chain");

    std::printf("beacons %zu (sync updates %llu)\nsolves %zu (checksum %.3f)\n"
                "chain beacons %llu (wifi fixes %llu, located APs %zu of %zu)\n",
                n, static_cast<unsigned long long>(updated), m, sum,
                static_cast<unsigned long long>(chain.beacons), static_cast<unsigned long long>(chain.wifi_fixes),
                chain.located, ten.aps);
    return 0;
}
