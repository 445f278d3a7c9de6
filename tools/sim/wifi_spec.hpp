// Simulator settings of one source, from its scenario table (see scenario_parse.hpp).
// Plain data, owned by the module that simulates the source.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "tools/sim/error_model.hpp"

namespace seampos::sim {

// ---- WiFi beacons (owned by wifi_sim) ----------------------------------------
struct WifiSpec {
    bool enabled = false;
    // Fields are added by the wifi simulator (AP clock h-parameters, time
    // reference gnss|network, sensitivity, channel plan, FTM settings, ...).
    std::map<std::string, double> params;
    std::string time_reference = "gnss";  // "gnss" | "network" (the thesis's baseline)
};

}  // namespace seampos::sim
