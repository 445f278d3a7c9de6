// Simulates beacons (wifi.pcap) and the AP clocks
// for every device of a scenario. docs/sim-wifi.md documents the model and byte layout.
#pragma once

#include <cstddef>
#include <filesystem>
#include <vector>

#include "tools/sim/source_sim.hpp"

namespace seampos::sim {

class WifiSimulator {
public:
    WifiSimulator(const World& world, ErrorModel model);
    // Writes device i's files into device_dir (the recording's <id>/ folder).
    std::vector<StreamWritten> write_device(std::size_t device, const std::filesystem::path& device_dir);
    // Ground truth of every AP (position and clock) as the recording's aps.csv.
    StreamWritten write_aps_csv(const std::filesystem::path& file) const;

private:
    const World& world_;
    ErrorModel model_;
};

}  // namespace seampos::sim
