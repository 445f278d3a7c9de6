// Top of the pure engine: measurements in, fixes out. Deterministic: the same
// measurement sequence gives the same fixes and clock mappings, bit for bit.
// No I/O, no clocks.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "engine/arbiter.hpp"
#include "engine/fix.hpp"
#include "engine/frame.hpp"
#include "engine/time.hpp"
#include "hal/measurement.hpp"

namespace seampos::engine {

struct EngineConfig {
    std::optional<Geodetic> origin;  // local frame anchor; first good fix when empty
    GnssErrorModel gnss;
    ClockMapperConfig time;          // every device's monotonic → UTC mapper (docs/time.md)
};

struct EngineCounters {
    std::uint64_t measurements = 0;
    std::uint64_t fixes = 0;
    std::uint64_t gnss_without_position = 0;  // epochs with no usable lat/lon (no fix)
    std::uint64_t gnss_without_time = 0;      // epochs without a dated UTC time: mapper not fed
};

class Engine {
public:
    explicit Engine(EngineConfig config);
    // Returns the fix this measurement produced, if any.
    std::optional<Fix> on_measurement(const hal::Measurement& m);
    const std::optional<LocalFrame>& frame() const { return frame_; }
    const EngineCounters& counters() const { return counters_; }

    // The clock mapper of one device (created by its first PPS edge or dated
    // GNSS epoch), or nullptr. PPS edges and GNSS fixes pair by device id.
    const ClockMapper* clock(const std::string& device) const;
    // Its current mapping, when it has one.
    std::optional<ClockMapping> clock_mapping(const std::string& device) const;
    // Every device's mapper, ordered by device id.
    const std::map<std::string, ClockMapper>& clocks() const { return clocks_; }

private:
    std::optional<Fix> on_gnss(const hal::GnssFix& g);
    ClockMapper& clock_of(const std::string& device);

    EngineConfig config_;
    std::optional<LocalFrame> frame_;
    Arbiter arbiter_;
    EngineCounters counters_;
    std::map<std::string, ClockMapper> clocks_;
};

}  // namespace seampos::engine
