// engine/shared_clock: APs whose clocks all follow one reference (a network's
// time server; thesis §4.5.3 simulates Net-time as "synchronising all WAPs
// clock with a single/reference WAP clock") share that reference's offset from
// UTC. Each AP's locator then learns the offset from the other APs' data too,
// as a GNSS receiver's clock bias is learnt from every satellite at once.
//
// Gaussian messages on a star: the shared offset is the hub, each AP's window
// a leaf. A leaf's message is what its own data say about its offset at its
// window's start (its posterior with the prior it was given divided out), so
// no AP hears its own data back; an AP's prior is the base prior with the
// other APs' messages, intersected (they share the devices' fix errors).
// Pure and deterministic; see docs/waploc.md "APs on one reference clock".
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include "engine/core/clock_mapping.hpp"
#include "engine/wifi/waploc.hpp"
#include "hal/time.hpp"

namespace seampos::engine {

// What one AP's data say about UTC − AP clock at t_utc (its window's start).
struct SharedClockMessage {
    hal::UtcTime t_utc;
    double utc_minus_ap_ns = 0.0;
    double var_ns2 = 0.0;
    double rate_ns_per_s = 0.0;       // the AP's fitted rate, to carry the message to another epoch
    double rate_var_ns2_per_s2 = 0.0;
};

struct SharedClockModel {
    // Each AP's own departure from the reference (its setting's error and its
    // wander since), 1σ; two APs differ by √2 times it.
    double reference_sigma_ns = 1.0;
    ClockNoise clock = kApClockNoise;  // an AP's wander between two window starts
    double gate_sigma = 5.0;           // a message further than this from the base prior is dropped
};

// The message of a solution whose window took a set-once offset prior; none
// when it took none (a held clock, a later window), or when its data add
// less than kMinMessageInformation of the prior's information (nothing to say,
// and dividing the prior out would only amplify the nonlinearity).
inline constexpr double kMinMessageInformation = 0.05;
std::optional<SharedClockMessage> shared_clock_message(const ApSolution& solution);

struct SharedClockPrior {
    ApOffsetPrior prior;
    std::size_t messages_used = 0;
    std::size_t messages_rejected = 0;  // beyond gate_sigma of the base prior
};

// The prior of an AP whose window starts at t0_utc: `base` (the configured
// set-once prior) combined with the other APs' messages, each carried to t0
// by its rate and widened by the two clocks' departure.
SharedClockPrior shared_clock_prior(const ApOffsetPrior& base, hal::UtcTime t0_utc,
                                    const std::vector<SharedClockMessage>& others, const SharedClockModel& model);

}  // namespace seampos::engine
