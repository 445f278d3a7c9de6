// The simulated world in ground truth: where each device is at any time, which
// zone it is in, what the radio path between two points loses, and how each
// device's monotonic clock reads true time. Deterministic for (scenario, seed).
// Times here are true time in int64 ns since the scenario's start.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "tools/sim/scenario.hpp"

namespace seampos::sim {

struct DeviceState {
    Eigen::Vector3d position_m = Eigen::Vector3d::Zero();  // ENU
    Eigen::Vector2d velocity_mps = Eigen::Vector2d::Zero();
    double heading_rad = 0.0;     // direction of travel, from east counter-clockwise (ENU yaw)
    double turn_rate_radps = 0.0;
    bool walking = false;         // false while standing (pauses, before start, static)
    std::string zone = "outdoor";
};

struct WallCount {
    int thick = 0;
    int thin = 0;
};

class World {
public:
    World(const Scenario& scenario, std::uint64_t seed);

    const Scenario& scenario() const { return scenario_; }
    std::uint64_t seed() const { return seed_; }
    std::int64_t duration_ns() const;
    std::size_t device_count() const { return scenario_.devices.size(); }
    const DeviceSpec& device(std::size_t i) const { return scenario_.devices[i]; }

    // Ground truth of device i at true time t_ns (0 <= t_ns <= duration_ns()).
    DeviceState state(std::size_t i, std::int64_t t_ns) const;
    // The zone containing a point: the first zone whose polygon holds it, else "outdoor".
    std::string zone_at(const Eigen::Vector2d& p_m) const;
    // Walls the straight segment a-b crosses.
    WallCount walls_between(const Eigen::Vector2d& a_m, const Eigen::Vector2d& b_m) const;
    // COST-231 multi-wall path loss (thesis eq 5.1), dB, at freq_mhz.
    double path_loss_db(const Eigen::Vector3d& a_m, const Eigen::Vector3d& b_m, double freq_mhz) const;

    // True time -> device i's CLOCK_MONOTONIC reading (offset + drift, docs/simulator.md).
    std::int64_t mono_ns(std::size_t i, std::int64_t t_ns) const;
    // Inverse of mono_ns (to the nearest ns).
    std::int64_t true_from_mono_ns(std::size_t i, std::int64_t mono_ns) const;
    std::int64_t utc_ns(std::int64_t t_ns) const { return scenario_.utc_start_ns + t_ns; }
    // Distance from p to the nearest wall (infinite without walls); GNSS multipath grows near walls.
    double distance_to_nearest_wall_m(const Eigen::Vector2d& p_m) const;

    // Heading changes at most this fast (a pedestrian turning on the spot), so the
    // IMU simulator sees a finite turn rate instead of a step.
    static constexpr double kMaxTurnRateRadps = 1.5707963267948966;  // 90 deg/s

    // One straight walk or pause, precomputed per device (legs are contiguous in time).
    struct Leg {
        std::int64_t t0_ns = 0;
        std::int64_t t1_ns = 0;
        Eigen::Vector2d p0_m = Eigen::Vector2d::Zero();
        Eigen::Vector2d p1_m = Eigen::Vector2d::Zero();
        bool walking = false;
        double heading_rad = 0.0;       // direction of travel; pauses keep the last one
        double turn_from_rad = 0.0;     // heading at t0; turns toward heading_rad at the max rate
    };
    const std::vector<Leg>& legs(std::size_t i) const { return legs_[i]; }

private:
    Scenario scenario_;
    std::uint64_t seed_;
    std::vector<std::vector<Leg>> legs_;  // per device
    std::vector<double> drift_ppm_;
    std::vector<std::int64_t> mono_start_ns_;
};

}  // namespace seampos::sim
