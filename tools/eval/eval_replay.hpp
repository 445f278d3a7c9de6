// Replays every device of a recording through its own engine, with the
// engines linked by an InProcessPeerBus, all devices' measurements merged in
// time order. Uses the daemon's replay driver (drivers/replay), so the
// evaluator sees exactly the measurements seamposd would.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "drivers/replay/recording.hpp"
#include "engine/engine.hpp"

namespace seampos::eval {

// One fix with what the evaluator needs beside it.
struct FixRecord {
    engine::Fix fix;
    std::optional<std::int64_t> t_utc_ns;  // fix.t_utc, or t_mono through the device clock
    std::optional<hal::GnssSky> sky;       // the sky of the fix's epoch (GNSS fixes)
    std::optional<hal::GnssSky> geometry;  // newest sky with >= 4 used satellites with az/el
};

struct DeviceRun {
    std::string id;
    std::vector<FixRecord> fixes;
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

ReplayRun replay_recording(const std::filesystem::path& dir,
                           const drivers::replay::Manifest& manifest);

// The device-monotonic time a measurement carries (its receive / assert time).
std::int64_t measurement_mono_ns(const hal::Measurement& m);

}  // namespace seampos::eval
