// Simulator settings of one source, from its scenario table (see scenario_parse.hpp).
// Plain data, owned by the module that simulates the source.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "tools/sim/error_model.hpp"

namespace seampos::sim {

// ---- Inertial (owned by imu_sim) ---------------------------------------------
// The [imu] table: a walking pedestrian holding a phone flat, read by a BMI160-like
// IIO accelerometer + gyroscope. docs/sim-imu.md gives each default's source.
struct ImuSpec {
    bool enabled = false;
    double rate_hz = 100.0;              // sensor output data rate (BMI160 ODR 100 Hz)
    double step_length_m = 0.5;          // thesis Table 5-2 true step size
    double step_length_sd_m = 0.02;      // step-to-step variation of the length
    double vertical_peak_mps2 = 2.5;     // vertical bounce per step (sinusoid amplitude)
    double forward_peak_mps2 = 1.0;      // forward surge per step
    double lateral_peak_mps2 = 0.5;      // sideways sway per stride (two steps)
    double max_turn_rate_dps = 180.0;    // body turn rate limit (World corners may be instant)
    int accel_range_g = 8;               // 2 | 4 | 8 | 16 (bmi160 in_accel_scale table)
    int gyro_range_dps = 500;            // 125 | 250 | 500 | 1000 | 2000
    double accel_noise_ug_rthz = 180.0;  // BMI160 datasheet output noise density
    double gyro_noise_dps_rthz = 0.007;  // BMI160 datasheet output noise density
    double accel_bias_sd_mg = 20.0;      // per-axis constant bias, 1 sigma
    double gyro_bias_sd_dps = 0.5;       // per-axis constant bias after the OS's calibration, 1 sigma
    double gyro_bias_walk_dps_rts = 0.002;  // bias random walk, deg/s per sqrt(s)
    double timestamp_jitter_us = 20.0;   // IRQ-to-timestamp latency spread, 1 sigma
    int scans_per_read = 10;             // scans a read() returns (buffer watermark)
    double read_latency_ms = 2.0;        // from the last scan's timestamp to read() returning
};

}  // namespace seampos::sim
