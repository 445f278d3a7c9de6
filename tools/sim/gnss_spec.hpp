// Simulator settings of one source, from its scenario table (see scenario_parse.hpp).
// Plain data, owned by the module that simulates the source.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "tools/sim/error_model.hpp"

namespace seampos::sim {

// ---- GNSS (owned by gnss_sim) ------------------------------------------------
struct GnssZoneModel {
    bool available = true;   // false: the receiver has no fix in this zone
    double uere_m = 1.5;     // 1-sigma pseudorange error; position error = UERE x DOP
    double tau_s = 20.0;     // Gauss-Markov correlation time of the per-satellite errors
};
struct GnssSpec {
    bool enabled = true;
    double rate_hz = 1.0;
    int satellites = 10;                         // in view, all used
    double mask_deg = 10.0;
    std::map<std::string, GnssZoneModel> zones;  // by zone name; "outdoor" always present
    double latency_s = 0.080;                    // first byte after the UTC second
    int baud = 9600;
    double pps_jitter_ns = 20.0;
    double geoid_sep_m = 45.9;
};

}  // namespace seampos::sim
