// Simulator settings of one source, from its scenario table (see scenario_parse.hpp).
// Plain data, owned by the module that simulates the source.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "tools/sim/error_model.hpp"

namespace seampos::sim {

// ---- Inertial (owned by imu_sim) ---------------------------------------------
struct ImuSpec {
    bool enabled = false;
    std::map<std::string, double> params;
};

}  // namespace seampos::sim
