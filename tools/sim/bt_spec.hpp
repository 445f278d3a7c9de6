// Simulator settings of one source, from its scenario table (see scenario_parse.hpp).
// Plain data, owned by the module that simulates the source.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "tools/sim/error_model.hpp"

namespace seampos::sim {

// ---- Bluetooth (owned by bt_sim) ---------------------------------------------
struct BtSpec {
    bool enabled = false;
    std::vector<std::vector<std::string>> piconets;  // device ids; the first is the initial master
    std::map<std::string, double> params;
    bool smsr = true;
};

}  // namespace seampos::sim
