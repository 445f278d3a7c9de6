// The list items of a scenario file: [[wall]], [[zone]], [[ap]], [[device]] and
// [[device_group]] (docs/simulator.md). Used by scenario.cpp only.
#pragma once

#include "tools/sim/core_toml.hpp"
#include "tools/sim/scenario.hpp"

namespace seampos::sim {

// Reads the "wall", "zone" and "ap" arrays of the top-level table into s.
void read_world_items(TomlReader& top, Scenario& s);
// Reads "device" then "device_group" into s.devices (ids unique; addresses generated).
void read_devices(TomlReader& top, Scenario& s);

}  // namespace seampos::sim
