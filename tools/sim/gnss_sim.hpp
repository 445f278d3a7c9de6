// Simulates each device's GNSS receiver: a satellite sky, position errors of
// UERE x the sky's geometry per zone, NMEA sentences on a serial line
// (gnss.nmea) and PPS edges (pps.csv). docs/simulator.md documents the model.
#pragma once

#include <cstddef>
#include <filesystem>
#include <vector>

#include "tools/sim/source_sim.hpp"

namespace seampos::sim {

class GnssSimulator {
public:
    GnssSimulator(const World& world, ErrorModel model);
    std::vector<StreamWritten> write_device(std::size_t device, const std::filesystem::path& device_dir);

private:
    const World& world_;
    ErrorModel model_;
};

}  // namespace seampos::sim
