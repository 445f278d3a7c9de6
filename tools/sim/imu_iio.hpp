// Writes a simulated IMU trace as a recorded iio/ folder (docs/iio.md): the sysfs
// description of a Bosch BMI160 as its kernel driver (drivers/iio/imu/bmi160) exposes
// it, the raw buffer bytes a reader of /dev/iio:deviceN gets, and the read() index.
#pragma once

#include <cstdint>
#include <filesystem>
#include <vector>

#include "drivers/imu/iio_decode.hpp"
#include "tools/sim/imu_walk.hpp"

namespace seampos::sim {

// Scale of one LSB for the spec's ranges, as the bmi160 driver reports them
// (in_accel_scale m/s², in_anglvel_scale rad/s). Throws ScenarioError for an unknown range.
double bmi160_accel_scale(int range_g);
double bmi160_gyro_scale(int range_dps);

// The description files (name, scales, sampling frequencies, timestamp clock, scan_elements).
drivers::imu::IioFiles bmi160_description(const ImuSpec& spec);

// The scans of a trace, quantised to the 16-bit registers (rounded, saturated) and laid
// out as `layout` says.
std::vector<std::uint8_t> encode_scans(const drivers::imu::IioLayout& layout, const ImuTrace& trace);

struct IioWritten {
    std::uint64_t scans = 0;
    std::uint64_t bytes = 0;  // all files of the folder
    std::uint64_t reads = 0;
};

// Creates iio_dir and writes the description, buffer.bin and buffer_reads.csv.
IioWritten write_iio_dir(const std::filesystem::path& iio_dir, const ImuSpec& spec, const ImuTrace& trace);

// <device>/imu_steps.csv, the true steps: "t_ns,t_mono_ns,step,length_m,east_m,north_m"
// (t_ns in UTC ns like truth.csv). Returns the bytes written.
std::uint64_t write_steps_csv(const std::filesystem::path& file, const ImuTrace& trace, std::int64_t utc_start_ns);

}  // namespace seampos::sim
