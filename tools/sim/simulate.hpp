// seampos sim: a scenario to a complete recording folder with ground truth.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "tools/sim/scenario.hpp"
#include "tools/sim/source_sim.hpp"

namespace seampos::sim {

struct SimOptions {
    std::optional<std::uint64_t> seed;  // the scenario's seed when empty
    ErrorModel error_model = ErrorModel::Thesis;
    bool progress = false;              // draw a progress bar on stderr
};

struct SimSummary {
    std::string scenario;
    std::uint64_t seed = 0;
    double device_seconds = 0.0;  // devices x duration
    double wall_s = 0.0;
    struct File {
        std::string path;  // relative to the recording folder
        std::uint64_t records = 0;
        std::uint64_t bytes = 0;
    };
    std::vector<File> files;
    std::uint64_t total_bytes = 0;
};

// Writes the recording into out_dir (created; must be empty or absent).
SimSummary simulate(const Scenario& scenario, const SimOptions& options,
                    const std::filesystem::path& out_dir);

}  // namespace seampos::sim
