// Top of the pure engine: measurements in, fixes out. Deterministic: the same
// measurement sequence gives the same fixes, bit for bit. No I/O, no clocks.
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include "engine/arbiter.hpp"
#include "engine/fix.hpp"
#include "engine/frame.hpp"
#include "hal/measurement.hpp"

namespace seampos::engine {

struct EngineConfig {
    std::optional<Geodetic> origin;  // local frame anchor; first good fix when empty
    GnssErrorModel gnss;
};

struct EngineCounters {
    std::uint64_t measurements = 0;
    std::uint64_t fixes = 0;
    std::uint64_t gnss_without_position = 0;  // epochs with no usable lat/lon (no fix)
};

class Engine {
public:
    explicit Engine(EngineConfig config);
    // Returns the fix this measurement produced, if any.
    std::optional<Fix> on_measurement(const hal::Measurement& m);
    const std::optional<LocalFrame>& frame() const { return frame_; }
    const EngineCounters& counters() const { return counters_; }

private:
    std::optional<Fix> on_gnss(const hal::GnssFix& g);

    EngineConfig config_;
    std::optional<LocalFrame> frame_;
    Arbiter arbiter_;
    EngineCounters counters_;
};

}  // namespace seampos::engine
