#include "tools/sim/imu_sim.hpp"

#include "tools/sim/scenario_parse.hpp"

namespace seampos::sim {

ImuSimulator::ImuSimulator(const World& world, ErrorModel model) : world_(world), model_(model) {}

std::vector<StreamWritten> ImuSimulator::write_device(std::size_t, const std::filesystem::path&) {
    return {};  // placeholder until the imu simulator lands
}

ImuSpec parse_imu_spec(const toml::table*, const std::string&) { return {}; }

}  // namespace seampos::sim
