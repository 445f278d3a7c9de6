#include "tools/sim/scenario.hpp"
// placeholder until the scenario loader lands
