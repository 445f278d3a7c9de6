// A synthetic ground-truth track for the IMU simulator tests: stand 1 s, walk east
// 24 m at 1.2 m/s, stand 5 s, turn left 90 degrees at 90 deg/s while walking, walk north.
#pragma once

#include <cmath>
#include <cstdint>
#include <numbers>

#include "tools/sim/imu_walk.hpp"

namespace seampos::sim::test {

inline constexpr double kSpeed = 1.2;
inline constexpr double kTurnRate = std::numbers::pi / 2.0;  // rad/s
inline constexpr std::int64_t kNs = 1'000'000'000;
inline constexpr std::int64_t kDuration = 50 * kNs;

inline DeviceState synthetic_state(std::int64_t t_ns) {
    const double t = static_cast<double>(t_ns) * 1e-9;
    DeviceState s;
    if (t < 1.0) return s;  // standing at the origin, heading east
    if (t < 21.0) {
        s.position_m = {kSpeed * (t - 1.0), 0.0, 0.0};
        s.velocity_mps = {kSpeed, 0.0};
        s.walking = true;
        return s;
    }
    s.position_m = {24.0, 0.0, 0.0};
    if (t < 26.0) return s;
    // Walking north from (24, 0); the heading turns from east to north over the first second.
    s.position_m = {24.0, kSpeed * (t - 26.0), 0.0};
    s.velocity_mps = {0.0, kSpeed};
    s.walking = true;
    s.heading_rad = std::min(std::numbers::pi / 2.0, kTurnRate * (t - 26.0));
    s.turn_rate_radps = t - 26.0 < 1.0 ? kTurnRate : 0.0;
    return s;
}

inline ImuTruthInput synthetic_truth() {
    ImuTruthInput in;
    in.state = synthetic_state;
    // A device clock 1000 s ahead and 20 ppm fast.
    in.mono_ns = [](std::int64_t t_ns) { return 1000 * kNs + t_ns + t_ns / 50'000; };
    in.duration_ns = kDuration;
    return in;
}

inline double synthetic_distance_m() { return kSpeed * 20.0 + kSpeed * 24.0; }

}  // namespace seampos::sim::test
