// The walking model behind the simulated IIO accelerometer and gyroscope: for one
// device, from its ground-truth track, the specific force and angular rate a phone
// held flat by a walking pedestrian measures at each sensor sample, with the
// sensor's bias, drift and noise, and the true steps. docs/sim-imu.md documents it.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <vector>

#include "tools/sim/imu_spec.hpp"
#include "tools/sim/world.hpp"

namespace seampos::sim {

// What the walk needs of the World for one device (so it can be tested on any track).
struct ImuTruthInput {
    std::function<DeviceState(std::int64_t t_ns)> state;     // true time -> truth
    std::function<std::int64_t(std::int64_t t_ns)> mono_ns;  // true time -> device CLOCK_MONOTONIC
    std::int64_t duration_ns = 0;
};

// One sensor sample, before quantisation to the 16-bit registers.
struct ImuSimSample {
    std::int64_t t_true_ns = 0;   // when the sensor sampled, true time
    std::int64_t t_stamp_ns = 0;  // its IIO timestamp, device CLOCK_MONOTONIC
    std::array<double, 3> accel_mps2{};       // measured: true + bias + noise (device frame)
    std::array<double, 3> gyro_radps{};
    std::array<double, 3> true_accel_mps2{};  // the specific force without sensor errors
    std::array<double, 3> true_gyro_radps{};
};

// A completed step: the moment the walked distance since the last step reached its length.
struct StepEvent {
    std::int64_t t_true_ns = 0;
    std::int64_t t_mono_ns = 0;
    std::uint64_t index = 0;  // 1, 2, ...
    double length_m = 0.0;
    Eigen::Vector2d position_m = Eigen::Vector2d::Zero();  // ENU, where the step ended
};

struct ImuTrace {
    std::vector<ImuSimSample> samples;
    std::vector<StepEvent> steps;
    double distance_m = 0.0;  // walked (horizontal) distance over the whole trace
    std::array<double, 3> gyro_bias_radps{};   // the constant part drawn for this device
    std::array<double, 3> accel_bias_mps2{};
};

inline constexpr double kStandardGravity_mps2 = 9.80665;

// Samples from the first ODR tick after t = 0 to duration_ns. Every draw comes from the
// streams "imu.clock", "imu.bias", "imu.noise", "imu.steps" with the device index.
ImuTrace simulate_walk(const ImuTruthInput& truth, const ImuSpec& spec, std::uint64_t seed,
                       std::size_t device);

// The per-sample white-noise sigma for a noise density at the spec's rate (bandwidth rate/2).
double accel_noise_sigma_mps2(const ImuSpec& spec);
double gyro_noise_sigma_radps(const ImuSpec& spec);

}  // namespace seampos::sim
