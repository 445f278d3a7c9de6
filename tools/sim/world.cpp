#include "tools/sim/world.hpp"
// placeholder until the world model lands
