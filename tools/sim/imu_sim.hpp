// Simulates inertial samples (iio/): a walking model read by an IIO accelerometer and gyroscope
// for every device of a scenario. docs/sim-imu.md documents the model, docs/iio.md the files.
#pragma once

#include <cstddef>
#include <filesystem>
#include <vector>

#include "tools/sim/source_sim.hpp"

namespace seampos::sim {

// The true steps beside iio/ (docs/sim-imu.md), for scoring step counting (thesis Table 5-2).
inline constexpr const char* kImuStepsFile = "imu_steps.csv";

class ImuSimulator {
public:
    ImuSimulator(const World& world, ErrorModel model);
    // Writes device i's files into device_dir (the recording's <id>/ folder).
    std::vector<StreamWritten> write_device(std::size_t device, const std::filesystem::path& device_dir);

private:
    const World& world_;
    ErrorModel model_;
};

}  // namespace seampos::sim
