// Replays every device of a recording through its own engine, with the
// engines linked by an InProcessPeerBus, all devices' measurements merged in
// time order. Uses the daemon's replay driver (drivers/replay), so the
// evaluator sees exactly the measurements seamposd would.
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "drivers/replay/recording.hpp"
#include "engine/engine.hpp"
#include "tools/eval/eval_aps.hpp"

namespace seampos::eval {

// One fix with what the evaluator needs beside it.
struct FixRecord {
    engine::Fix fix;
    std::optional<std::int64_t> t_utc_ns;  // fix.t_utc, or t_mono through the device clock
    std::optional<hal::GnssSky> sky;       // the sky of the fix's epoch (GNSS fixes)
    std::optional<hal::GnssSky> geometry;  // newest sky with >= 4 used satellites with az/el
    // WiFi fixes: the device's beacons in the engine's position window before
    // the fix (t_mono − position_window_s, t_mono], for the fix's bound.
    std::vector<HeardBeacon> heard;
};

struct DeviceRun {
    std::string id;
    std::vector<FixRecord> fixes;          // published (EngineOutput::published)
    // Every module's fixes (EngineOutput::candidates of each measurement); the
    // published one is among them, so by_module never loses a module.
    std::vector<FixRecord> module_fixes;
    std::vector<ApSample> ap_samples;      // located APs at each whole UTC second
    // Every AP whose locator holds a solved position at each whole UTC second,
    // located or not (the thesis's Table 4-1 scores every AP's estimate).
    std::vector<ApSample> ap_estimate_samples;
    engine::EngineCounters counters;
    std::uint64_t measurements = 0;
    std::optional<std::int64_t> first_mono_ns;
    std::optional<std::int64_t> last_mono_ns;
};

struct ReplayRun {
    std::vector<DeviceRun> devices;  // in manifest order
    std::uint64_t measurements = 0;
    std::uint64_t peer_published = 0;
    std::uint64_t peer_delivered = 0;
};

struct ReplayOptions {
    // Every engine's configuration (tools/eval/eval_config.hpp: from a config
    // file); its origin is replaced by the manifest's.
    engine::EngineConfig engine;
    std::map<std::string, Eigen::Vector3d> ap_truth;  // upper-case bssid → true ENU (for bounds)
    // Given to every engine through Engine::load_ap before the replay ("known
    // APs", thesis §3.5.2), converted to WGS84 with the manifest origin.
    std::vector<ApTruth> known_aps;
    double known_ap_sigma_m = 0.1;                 // their stated 1σ per axis
};

ReplayRun replay_recording(const std::filesystem::path& dir, const drivers::replay::Manifest& manifest,
                           const ReplayOptions& options = {});

// The device-monotonic time a measurement carries (its receive / assert time).
std::int64_t measurement_mono_ns(const hal::Measurement& m);

}  // namespace seampos::eval
