// Simulates Bluetooth HCI traffic (bt.btsnoop): links, clock reads, RSSI, ranging reports
// for every device of a scenario. docs/sim-bt.md documents the model and byte layout.
#pragma once

#include <cstddef>
#include <filesystem>
#include <vector>

#include "tools/sim/source_sim.hpp"

namespace seampos::sim {

class BtSimulator {
public:
    BtSimulator(const World& world, ErrorModel model);
    // Writes device i's files into device_dir (the recording's <id>/ folder).
    std::vector<StreamWritten> write_device(std::size_t device, const std::filesystem::path& device_dir);

private:
    const World& world_;
    ErrorModel model_;
};

}  // namespace seampos::sim
