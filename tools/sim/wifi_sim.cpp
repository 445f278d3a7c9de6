#include "tools/sim/wifi_sim.hpp"

#include "tools/sim/scenario_parse.hpp"

namespace seampos::sim {

WifiSimulator::WifiSimulator(const World& world, ErrorModel model) : world_(world), model_(model) {}

std::vector<StreamWritten> WifiSimulator::write_device(std::size_t, const std::filesystem::path&) {
    return {};  // placeholder until the wifi simulator lands
}

StreamWritten WifiSimulator::write_aps_csv(const std::filesystem::path&) const { return {"aps.csv", 0, 0}; }

WifiSpec parse_wifi_spec(const toml::table*, const std::string&) { return {}; }

}  // namespace seampos::sim
