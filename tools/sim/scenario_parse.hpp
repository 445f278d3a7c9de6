// Parsers of each source's scenario table. Each source module implements its own
// (gnss_sim.cpp, wifi_sim.cpp, bt_sim.cpp, imu_sim.cpp); scenario.cpp calls them.
// They throw ScenarioError("<where>: <key>: <what is wrong>") on bad values and
// on unknown keys, so a typo in a scenario file never passes silently.
#pragma once

#include <string>

#include <toml++/toml.h>

#include "tools/sim/scenario.hpp"

namespace seampos::sim {

// `table` is the scenario's [gnss] / [wifi] / [bt] / [imu] table, or nullptr when absent.
GnssSpec parse_gnss_spec(const toml::table* table, const std::string& where);
WifiSpec parse_wifi_spec(const toml::table* table, const std::string& where);
BtSpec parse_bt_spec(const toml::table* table, const std::string& where);
ImuSpec parse_imu_spec(const toml::table* table, const std::string& where);

}  // namespace seampos::sim
