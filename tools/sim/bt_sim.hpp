// Simulates Bluetooth HCI traffic (bt.btsnoop): links, clock reads, RSSI, ranging reports
// for every device of a scenario. docs/sim-bt.md documents the model and byte layout.
#pragma once

#include <cstddef>
#include <filesystem>
#include <map>
#include <vector>

#include "tools/sim/bt_piconet.hpp"
#include "tools/sim/source_sim.hpp"

namespace seampos::sim {

class BtSimulator {
public:
    // Resolves the piconets; throws ScenarioError for unusable ones.
    BtSimulator(const World& world, ErrorModel model);
    // Writes device i's files into device_dir (the recording's <id>/ folder).
    std::vector<StreamWritten> write_device(std::size_t device, const std::filesystem::path& device_dir);

    // The piconets as device indices ([0] = initial master), after defaults and has_bt.
    const std::vector<std::vector<std::size_t>>& piconets() const { return piconets_; }
    // The whole simulated traffic of one piconet (deterministic: recomputed on demand).
    bt::PiconetTrace simulate(std::size_t piconet) const;

private:
    struct Assignment {
        std::size_t piconet = 0;
        std::size_t member = 0;
        bool assigned = false;
    };
    const World& world_;
    ErrorModel model_;
    std::vector<std::vector<std::size_t>> piconets_;
    std::vector<Assignment> assignment_;              // per device
    std::vector<bt::BdAddr> addr_;                    // per device
    std::map<std::size_t, bt::PiconetTrace> cache_;   // piconet -> trace, until all members are written
    std::map<std::size_t, std::size_t> written_;      // piconet -> members written
};

}  // namespace seampos::sim
