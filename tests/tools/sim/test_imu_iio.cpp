// The simulated iio/ folder read back through the IIO decoder, the [imu] table, and
// the simulator on a World built from a scenario.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "drivers/imu/iio_decode.hpp"
#include "drivers/imu/iio_files.hpp"
#include "tests/tools/sim/test_imu_walk.hpp"
#include "tools/sim/imu_iio.hpp"
#include "tools/sim/imu_sim.hpp"
#include "tools/sim/scenario.hpp"
#include "tools/sim/scenario_parse.hpp"
#include "tools/sim/world.hpp"

namespace fs = std::filesystem;
namespace iio = seampos::drivers::imu;
using namespace seampos::sim;

namespace {

fs::path fresh_dir(const std::string& name) {
    const fs::path p = fs::path(SEAMPOS_BINARY_DIR) / "test-output" / ("imu-" + name);
    fs::remove_all(p);
    fs::create_directories(p);
    return p;
}

std::vector<std::uint8_t> slurp(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    std::vector<std::uint8_t> v(static_cast<std::size_t>(fs::file_size(p)));
    in.read(reinterpret_cast<char*>(v.data()), static_cast<std::streamsize>(v.size()));
    return v;
}

// Decodes <dir>/iio/ the way a replay would: description files, then buffer.bin.
std::vector<seampos::hal::ImuSample> decode_dir(const fs::path& iio_dir, iio::IioDecodeStats& stats) {
    const auto layout = iio::parse_iio_layout(iio::read_iio_files(iio_dir));
    EXPECT_TRUE(layout.layout) << layout.error;
    if (!layout.layout) return {};
    return iio::decode_buffer(*layout.layout, slurp(iio_dir / iio::kIioBufferFile), "dev0", stats);
}

}  // namespace

TEST(ImuIio, FolderDecodesToTheSimulatedSamplesWithinQuantisation) {
    ImuSpec spec;
    spec.enabled = true;
    const ImuTrace trace = simulate_walk(test::synthetic_truth(), spec, 3, 0);
    const fs::path dir = fresh_dir("roundtrip");
    const IioWritten w = write_iio_dir(dir / "iio", spec, trace);
    EXPECT_EQ(w.scans, trace.samples.size());
    iio::IioDecodeStats stats;
    const auto got = decode_dir(dir / "iio", stats);
    ASSERT_EQ(got.size(), trace.samples.size());
    EXPECT_EQ(stats.bad_scans, 0U);
    EXPECT_EQ(stats.truncated_bytes, 0U);
    const double qa = bmi160_accel_scale(spec.accel_range_g) / 2.0 + 1e-12;
    const double qg = bmi160_gyro_scale(spec.gyro_range_dps) / 2.0 + 1e-12;
    for (std::size_t i = 0; i < got.size(); ++i) {
        const auto& s = trace.samples[i];
        ASSERT_EQ(seampos::hal::to_ns(got[i].t), s.t_stamp_ns);
        for (std::size_t a = 0; a < 3; ++a) {
            ASSERT_NEAR(got[i].accel_mps2[a], s.accel_mps2[a], qa) << i << " " << a;
            ASSERT_NEAR(got[i].gyro_radps[a], s.gyro_radps[a], qg) << i << " " << a;
        }
    }
}

TEST(ImuIio, DescriptionIsABmi160AndReadsCoverTheBuffer) {
    ImuSpec spec;
    spec.scans_per_read = 7;
    const ImuTrace trace = simulate_walk(test::synthetic_truth(), spec, 3, 0);
    const fs::path dir = fresh_dir("files");
    const IioWritten w = write_iio_dir(dir / "iio", spec, trace);
    const auto files = iio::read_iio_files(dir / "iio");
    EXPECT_EQ(files.at("name"), "bmi160\n");
    EXPECT_EQ(files.at("in_accel_scale"), "0.002394\n");
    EXPECT_EQ(files.at("in_anglvel_scale"), "0.000266\n");
    EXPECT_EQ(files.at("in_accel_sampling_frequency"), "100.000000\n");
    EXPECT_EQ(files.at("scan_elements/in_timestamp_type"), "le:s64/64>>0\n");
    EXPECT_EQ(files.at("scan_elements/in_accel_x_index"), "7\n");
    EXPECT_FALSE(files.contains(std::string(iio::kIioBufferFile)));
    const auto buffer_bytes = fs::file_size(dir / "iio" / iio::kIioBufferFile);
    EXPECT_EQ(buffer_bytes, trace.samples.size() * 24U);
    std::ifstream reads(dir / "iio" / iio::kIioReadsFile);
    std::string line;
    std::getline(reads, line);
    EXPECT_EQ(line, iio::kIioReadsHeader);
    std::uint64_t total = 0, rows = 0;
    std::int64_t last = 0;
    while (std::getline(reads, line)) {
        const auto r = iio::parse_iio_read(line);
        ASSERT_TRUE(r) << line;
        EXPECT_GT(r->t_read_ns, last);
        last = r->t_read_ns;
        total += r->bytes;
        ++rows;
    }
    EXPECT_EQ(total, buffer_bytes);
    EXPECT_EQ(rows, w.reads);
    EXPECT_EQ(rows, (trace.samples.size() + 6) / 7);
}

TEST(ImuIio, SaturatesAtTheRangeInsteadOfWrapping) {
    ImuSpec spec;
    spec.accel_range_g = 2;
    ImuTrace trace;
    ImuSimSample s;
    s.t_stamp_ns = 5;
    s.accel_mps2 = {100.0, -100.0, 9.8};
    s.gyro_radps = {0.0, 0.0, 1.0};
    trace.samples.push_back(s);
    const fs::path dir = fresh_dir("saturate");
    write_iio_dir(dir / "iio", spec, trace);
    iio::IioDecodeStats stats;
    const auto got = decode_dir(dir / "iio", stats);
    ASSERT_EQ(got.size(), 1U);
    EXPECT_NEAR(got[0].accel_mps2[0], 32767 * 0.000598, 1e-9);
    EXPECT_NEAR(got[0].accel_mps2[1], -32768 * 0.000598, 1e-9);
    EXPECT_NEAR(got[0].gyro_radps[2], 1.0, 0.000266);
}

TEST(ImuSpecParse, KeysDefaultsAndErrors) {
    const auto parse = [](const char* text) {
        const toml::table t = toml::parse(text);
        return parse_imu_spec(t.get_as<toml::table>("imu"), "test.toml");
    };
    const ImuSpec d = parse_imu_spec(nullptr, "x");
    EXPECT_FALSE(d.enabled);
    EXPECT_DOUBLE_EQ(d.step_length_m, 0.5);
    const ImuSpec s = parse("[imu]\nenabled = true\nrate_hz = 200\nstep_length_m = 0.6\ngyro_range_dps = 2000\n");
    EXPECT_TRUE(s.enabled);
    EXPECT_DOUBLE_EQ(s.rate_hz, 200.0);
    EXPECT_DOUBLE_EQ(s.step_length_m, 0.6);
    EXPECT_EQ(s.gyro_range_dps, 2000);
    EXPECT_THROW(parse("[imu]\nstep_lenght_m = 0.6\n"), ScenarioError);
    EXPECT_THROW(parse("[imu]\naccel_range_g = 3\n"), ScenarioError);
    EXPECT_THROW(parse("[imu]\nrate_hz = 0\n"), ScenarioError);
    EXPECT_THROW(parse("[imu]\nenabled = 1\n"), ScenarioError);
    try {
        parse("[imu]\nbogus = 1\n");
        FAIL();
    } catch (const ScenarioError& e) {
        EXPECT_NE(std::string(e.what()).find("bogus"), std::string::npos) << e.what();
    }
}

namespace {

constexpr const char* kScenario = R"(
name = "imu-walk"
duration_s = 90
seed = 5
[[device]]
id = "walker"
motion = "waypoints"
waypoints = [[0, 0], [30, 0], [30, 20], [0, 20]]
pause_s = [0, 4, 0, 0]
speed_mps = 1.0
start_s = 3
[[device]]
id = "still"
position = [5, 5]
[[device]]
id = "noimu"
position = [6, 6]
sources = ["gnss"]
[imu]
enabled = true
)";

}  // namespace

TEST(ImuSimulator, WritesEveryImuDeviceOfAWorld) {
    const Scenario sc = parse_scenario(kScenario, "imu-walk.toml");
    const World world(sc, sc.seed);
    ImuSimulator sim(world, ErrorModel::Thesis);
    const fs::path dir = fresh_dir("world");
    const auto walker = sim.write_device(0, dir / "walker");
    ASSERT_EQ(walker.size(), 2U);
    EXPECT_EQ(walker[0].stream, "iio");
    EXPECT_EQ(walker[0].records, static_cast<std::uint64_t>(90 * 100));
    EXPECT_EQ(walker[0].bytes, [&] {
        std::uint64_t b = 0;
        for (const auto& e : fs::recursive_directory_iterator(dir / "walker" / "iio")) b += e.is_regular_file() ? e.file_size() : 0;
        return b;
    }());
    EXPECT_TRUE(sim.write_device(2, dir / "noimu").empty());
    const auto still = sim.write_device(1, dir / "still");
    ASSERT_EQ(still.size(), 2U);
    EXPECT_EQ(still[1].records, 0U);  // a static device takes no steps

    // 30 + 20 + 30 m of waypoints, all inside the 90 s: steps = distance / 0.5 m.
    EXPECT_NEAR(static_cast<double>(walker[1].records), 160.0, 0.03 * 160.0);
    std::ifstream steps(dir / "walker" / kImuStepsFile);
    std::string header;
    std::getline(steps, header);
    EXPECT_EQ(header, "t_ns,t_mono_ns,step,length_m,east_m,north_m");
    iio::IioDecodeStats stats;
    const auto got = decode_dir(dir / "walker" / "iio", stats);
    ASSERT_EQ(got.size(), walker[0].records);
    EXPECT_EQ(stats.bad_scans, 0U);
    // Integrated gyro z: two left turns of 90 degrees (east -> north -> west), plus bias.
    double yaw = 0.0;
    for (std::size_t i = 1; i < got.size(); ++i) {
        yaw += got[i].gyro_radps[2] * static_cast<double>(seampos::hal::to_ns(got[i].t) - seampos::hal::to_ns(got[i - 1].t)) * 1e-9;
    }
    EXPECT_NEAR(yaw, std::numbers::pi, 0.1 + 90.0 * 3.0 * 0.5 * std::numbers::pi / 180.0);
    // Device timestamps are the World's clock for that device.
    EXPECT_GE(seampos::hal::to_ns(got.front().t), world.mono_ns(0, 0));
    EXPECT_LT(seampos::hal::to_ns(got.front().t), world.mono_ns(0, 11'000'000));
}

TEST(ImuSimulator, SameScenarioAndSeedSameBytes) {
    const Scenario sc = parse_scenario(kScenario, "imu-walk.toml");
    const fs::path dir = fresh_dir("determinism");
    for (const char* run : {"a", "b"}) {
        const World world(sc, 9);
        ImuSimulator(world, ErrorModel::Realistic).write_device(0, dir / run);
    }
    EXPECT_EQ(slurp(dir / "a" / "iio" / "buffer.bin"), slurp(dir / "b" / "iio" / "buffer.bin"));
    EXPECT_EQ(slurp(dir / "a" / kImuStepsFile), slurp(dir / "b" / kImuStepsFile));
    const World other(sc, 10);
    ImuSimulator(other, ErrorModel::Realistic).write_device(0, dir / "c");
    EXPECT_NE(slurp(dir / "a" / "iio" / "buffer.bin"), slurp(dir / "c" / "iio" / "buffer.bin"));
}
