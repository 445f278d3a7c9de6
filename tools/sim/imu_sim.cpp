// The World side of the IMU simulator (walk model in imu_walk, files in imu_iio) and
// the [imu] scenario table.
#include "tools/sim/imu_sim.hpp"

#include "drivers/imu/iio_files.hpp"
#include "tools/sim/core_toml.hpp"
#include "tools/sim/imu_iio.hpp"
#include "tools/sim/imu_walk.hpp"
#include "tools/sim/scenario_parse.hpp"

namespace seampos::sim {

ImuSimulator::ImuSimulator(const World& world, ErrorModel model) : world_(world), model_(model) {}

// The sensor model is the same under both error models: the thesis's own IMU model
// (App B.4) works per step on the heading, not on sensor samples (docs/sim-imu.md).
std::vector<StreamWritten> ImuSimulator::write_device(std::size_t device, const std::filesystem::path& device_dir) {
    const ImuSpec& spec = world_.scenario().imu;
    if (!spec.enabled || !world_.device(device).has_imu) return {};
    ImuTruthInput truth;
    truth.state = [this, device](std::int64_t t_ns) { return world_.state(device, t_ns); };
    truth.mono_ns = [this, device](std::int64_t t_ns) { return world_.mono_ns(device, t_ns); };
    truth.duration_ns = world_.duration_ns();
    const ImuTrace trace = simulate_walk(truth, spec, world_.seed(), device);
    const IioWritten iio = write_iio_dir(device_dir / drivers::imu::kIioStream, spec, trace);
    const std::uint64_t steps_bytes =
        write_steps_csv(device_dir / kImuStepsFile, trace, world_.scenario().utc_start_ns);
    return {{std::string(drivers::imu::kIioStream), iio.scans, iio.bytes},
            {std::string(kImuStepsFile), trace.steps.size(), steps_bytes}};
}

ImuSpec parse_imu_spec(const toml::table* table, const std::string& where) {
    ImuSpec s;
    if (table == nullptr) return s;
    TomlReader r(*table, where, "imu");
    r.boolean("enabled", s.enabled);
    r.number("rate_hz", s.rate_hz, 1.0, 1600.0);
    r.number("step_length_m", s.step_length_m, 0.2, 1.5);
    r.number("step_length_sd_m", s.step_length_sd_m, 0.0, 0.3);
    r.number("vertical_peak_mps2", s.vertical_peak_mps2, 0.0, 20.0);
    r.number("forward_peak_mps2", s.forward_peak_mps2, 0.0, 20.0);
    r.number("lateral_peak_mps2", s.lateral_peak_mps2, 0.0, 20.0);
    r.number("max_turn_rate_dps", s.max_turn_rate_dps, 1.0, 2000.0);
    if (r.integer("accel_range_g", s.accel_range_g, 2, 16)) {
        if (s.accel_range_g != 2 && s.accel_range_g != 4 && s.accel_range_g != 8 && s.accel_range_g != 16) {
            r.fail("accel_range_g", "must be 2, 4, 8 or 16");
        }
    }
    if (r.integer("gyro_range_dps", s.gyro_range_dps, 125, 2000)) {
        const int g = s.gyro_range_dps;
        if (g != 125 && g != 250 && g != 500 && g != 1000 && g != 2000) {
            r.fail("gyro_range_dps", "must be 125, 250, 500, 1000 or 2000");
        }
    }
    r.number("accel_noise_ug_rthz", s.accel_noise_ug_rthz, 0.0, 1e5);
    r.number("gyro_noise_dps_rthz", s.gyro_noise_dps_rthz, 0.0, 10.0);
    r.number("accel_bias_sd_mg", s.accel_bias_sd_mg, 0.0, 1000.0);
    r.number("gyro_bias_sd_dps", s.gyro_bias_sd_dps, 0.0, 100.0);
    r.number("gyro_bias_walk_dps_rts", s.gyro_bias_walk_dps_rts, 0.0, 10.0);
    r.number("timestamp_jitter_us", s.timestamp_jitter_us, 0.0, 10000.0);
    r.integer("scans_per_read", s.scans_per_read, 1, 1000);
    r.number("read_latency_ms", s.read_latency_ms, 0.0, 1000.0);
    r.finish();
    return s;
}

}  // namespace seampos::sim
