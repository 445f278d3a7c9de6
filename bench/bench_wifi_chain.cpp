// ns per beacon through the WiFi path (issue #5): radiotap + beacon decode,
// the beacon's timing, the AP clock sync update, and one beacon through the
// engine's WifiChain (sync + pairing with fixes + locator + positioning,
// amortised over a 120 s walk past 10 APs). BM_ApSolve lives in bench_waploc.
// Inputs: bench/wifi_bench_support (simulated frames, the simulator's encoder)
// and, for BM_BeaconDecodeRealCapture, a real capture from /work/shared.
// Figures and commands: docs/benchmarks.md. Nothing here asserts a timing.
#include <benchmark/benchmark.h>

#include <filesystem>
#include <optional>

#include "bench/wifi_bench_support.hpp"
#include "drivers/wifi/monitor_frame.hpp"
#include "drivers/wifi/pcap_file.hpp"
#include "engine/wifi/sync.hpp"
#include "engine/wifi/chain.hpp"

namespace {

using namespace seampos;

// The beacon's timing as the chain uses a GNSS-timed radio's radiotap timestamp
// (UTC ns, its accuracy as 1σ); the kernel time through the mapping otherwise.
std::optional<engine::BeaconTiming> timing_of(const hal::WifiBeacon& b, const engine::ClockMapping& m) {
    auto t = engine::beacon_timing(b, m);
    if (t && b.rx_timestamp) {
        t->t_rx_utc = hal::utc_from_ns(b.rx_timestamp->value_ns);
        t->t_rx_sigma_ns = b.rx_timestamp->accuracy ? static_cast<double>(*b.rx_timestamp->accuracy) : 100.0;
    }
    return t;
}

const std::vector<bench::SimFrame>& one_ap_frames() {
    static const auto frames = [] {
        bench::WifiBenchScenario s;
        s.aps = 1;
        s.duration_s = 600.0;  // 5860 beacons: the filter is in steady state for most
        return bench::make_beacon_frames(s);
    }();
    return frames;
}

void BM_BeaconDecode(benchmark::State& state) {
    const auto& frames = one_ap_frames();
    drivers::wifi::FrameCounters counters;
    std::size_t i = 0;
    for (auto _ : state) {
        const auto& f = frames[i];
        benchmark::DoNotOptimize(drivers::wifi::decode_monitor_frame(f.bytes, hal::mono_from_ns(f.t_rx_mono_ns),
                                                                      bench::kDevice, counters));
        if (++i == frames.size()) i = 0;
    }
    state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_BeaconDecode);

// decode_monitor_frame → beacon_timing → ApClockSync::on_beacon, one AP in
// receive order; the stream restarts (with a fresh filter) every 5860 beacons.
void BM_BeaconDecodeAndSync(benchmark::State& state) {
    const auto& frames = one_ap_frames();
    const engine::ClockMapping mapping = bench::make_clock_mapping();
    drivers::wifi::FrameCounters counters;
    std::optional<engine::ApClockSync> sync(std::in_place);
    std::size_t i = 0;
    std::uint64_t updated = 0;
    for (auto _ : state) {
        const auto& f = frames[i];
        const auto beacon =
            drivers::wifi::decode_monitor_frame(f.bytes, hal::mono_from_ns(f.t_rx_mono_ns), bench::kDevice, counters);
        if (beacon) {
            if (const auto t = timing_of(*beacon, mapping)) {
                updated += sync->on_beacon(*t) == engine::SyncOutcome::Updated ? 1 : 0;
            }
        }
        if (++i == frames.size()) {
            i = 0;
            sync.emplace();
        }
    }
    state.SetItemsProcessed(state.iterations());
    state.counters["updated_fraction"] =
        benchmark::Counter(static_cast<double>(updated) / static_cast<double>(state.iterations()));
}
BENCHMARK(BM_BeaconDecodeAndSync);

// Real hardware frames (Linux 3.8 wlan0 capture, 3220 frames of which 2882
// beacons, no TSFT; docs/benchmarks.md names the file): decode only.
void BM_BeaconDecodeRealCapture(benchmark::State& state) {
    const std::filesystem::path file =
        std::filesystem::path(SEAMPOS_SHARED_DIR) / "data/captures/wifi/radiotap-decoder-java_full_first60s.pcapng";
    if (!std::filesystem::exists(file)) {
        state.SkipWithError("capture not found (needs /work/shared)");
        return;
    }
    const auto records = drivers::wifi::read_pcap_file(file);
    drivers::wifi::FrameCounters counters;
    std::size_t i = 0;
    for (auto _ : state) {
        const auto& r = records[i];
        benchmark::DoNotOptimize(
            drivers::wifi::decode_monitor_frame(r.data, hal::mono_from_ns(r.t_ns), bench::kDevice, counters));
        if (++i == records.size()) i = 0;
    }
    state.SetItemsProcessed(state.iterations());
    state.counters["beacon_fraction"] =
        benchmark::Counter(static_cast<double>(counters.beacons) / static_cast<double>(counters.frames));
}
BENCHMARK(BM_BeaconDecodeRealCapture);

// One beacon through engine::WifiChain::on_beacon, the device's 1 Hz GNSS fixes
// fed in between (their cost included): a 120 s walk, 10 APs at 100 TU
// (97.7 beacons/s); a new chain at every restart of the stream.
void BM_WifiChainBeacon(benchmark::State& state) {
    const bench::WifiBenchScenario s;
    const auto frames = bench::make_beacon_frames(s);
    const engine::LocalFrame frame = bench::make_local_frame();
    const std::optional<engine::LocalFrame> frame_opt = frame;
    const auto fixes = bench::make_gnss_fixes(s, frame);
    const std::optional<engine::ClockMapping> mapping = bench::make_clock_mapping();
    drivers::wifi::FrameCounters counters;
    std::optional<engine::WifiChain> chain(std::in_place);
    std::size_t i = 0;
    std::size_t next_fix = 0;
    std::uint64_t fixes_out = 0;
    for (auto _ : state) {
        const auto& f = frames[i];
        while (next_fix < fixes.size() && hal::to_ns(fixes[next_fix].t_mono) <= f.t_rx_mono_ns) {
            chain->on_gnss_fix(fixes[next_fix++], frame);
        }
        if (auto b = drivers::wifi::decode_monitor_frame(f.bytes, hal::mono_from_ns(f.t_rx_mono_ns), bench::kDevice,
                                                         counters)) {
            fixes_out += chain->on_beacon(*b, mapping, frame_opt).fix ? 1 : 0;
        }
        if (++i == frames.size()) {
            i = 0;
            next_fix = 0;
            state.counters["located_aps"] = benchmark::Counter(static_cast<double>(
                std::count_if(chain->aps().begin(), chain->aps().end(),
                              [](const auto& kv) { return kv.second.location.valid; })));
            chain.emplace();
        }
    }
    state.SetItemsProcessed(state.iterations());
    state.counters["wifi_fixes_per_beacon"] =
        benchmark::Counter(static_cast<double>(fixes_out) / static_cast<double>(state.iterations()));
}
BENCHMARK(BM_WifiChainBeacon)->MinTime(3.0);

}  // namespace

BENCHMARK_MAIN();
