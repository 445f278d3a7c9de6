#include "tools/sim/bt_sim.hpp"

#include "tools/sim/scenario_parse.hpp"

namespace seampos::sim {

BtSimulator::BtSimulator(const World& world, ErrorModel model) : world_(world), model_(model) {}

std::vector<StreamWritten> BtSimulator::write_device(std::size_t, const std::filesystem::path&) {
    return {};  // placeholder until the bt simulator lands
}

BtSpec parse_bt_spec(const toml::table*, const std::string&) { return {}; }

}  // namespace seampos::sim
