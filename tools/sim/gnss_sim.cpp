#include "tools/sim/gnss_sim.hpp"
// placeholder until the GNSS simulator lands
