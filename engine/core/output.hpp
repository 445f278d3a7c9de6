// What the engine hands back for one measurement (docs/engine.md "The output
// contract"): the fix it published, every module's candidate, the messages for
// the peers, and what became of the measurement. Everything a caller needs is
// here, so nobody reads the engine's internals (counters, a side channel) to
// learn what one measurement did.
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include "engine/core/fix.hpp"
#include "engine/core/peer.hpp"

namespace seampos::engine {

// What the engine did with one measurement. accepted() says whether a module
// used it; the other values say why not, or which part was missing.
enum class MeasurementOutcome : std::uint8_t {
    Accepted,                   // every part of it was used
    GnssWithoutTime,            // accepted: a fix, but no dated time to feed the clock
    GnssWithoutPosition,        // accepted: its time fed the clock; no position, no fix
    GnssWithoutTimeOrPosition,  // neither a dated time nor a usable position
    PpsImplausible,             // a monotonic time no device clock can read: dropped
    PpsOutOfOrder,              // earlier than the previous edge: dropped
    PpsDoubled,                 // within 0.5 s of the previous edge: dropped
    PpsGated,                   // labelled, but its innovation failed the gate
    PpsUnlabelled,              // kept, waiting for an NMEA time to name its second
    BeaconNotUsed,              // WiFi off, or no clock mapping or frame to time it with
    RangeNotUsed,               // FTM off, implausible, or no clock mapping
    NotConsumedYet,             // no module consumes this type yet (sky, source, IMU)
};

const char* to_string(MeasurementOutcome outcome);
bool accepted(MeasurementOutcome outcome);

struct EngineOutput {
    MeasurementOutcome outcome = MeasurementOutcome::NotConsumedYet;
    // The fix the arbiter published (engine/core/arbiter.hpp), if any; it is
    // also among the candidates.
    std::optional<Fix> published;
    // Every fix a module produced from this measurement, published or not, in
    // the order the modules produced them (eval scores each module).
    std::vector<Fix> candidates;
    // For every peer, in this order (sequence numbers increase along it). The
    // caller's transport delivers them; the engine never calls out.
    std::vector<PeerMessage> peer_messages;
};

}  // namespace seampos::engine
