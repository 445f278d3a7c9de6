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
// A zone without an entry in `zones` has no fix (indoors: the thesis's premise).
struct GnssSpec {
    bool enabled = true;
    double rate_hz = 1.0;
    int satellites = 10;                         // in view, all used (at most 12: one GSA)
    double mask_deg = 10.0;
    double sky_drift_deg_per_min = 0.25;         // azimuth motion of each satellite (sign random)
    std::map<std::string, GnssZoneModel> zones;  // by zone name; "outdoor" always present
    // --error-model realistic (docs/simulator.md): phone-grade UERE, worse near walls.
    double realistic_uere_factor = 2.0;          // x the zone's uere_m
    double near_wall_extra_uere_m = 6.0;         // added at a wall, fading to 0 at near_wall_m
    double near_wall_m = 30.0;
    double latency_s = 0.080;                    // first byte after the UTC second
    int baud = 9600;
    double pps_jitter_ns = 20.0;
    double geoid_sep_m = 45.9;
};

}  // namespace seampos::sim
