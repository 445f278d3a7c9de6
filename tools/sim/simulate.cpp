#include "tools/sim/simulate.hpp"
// placeholder until the orchestrator lands
