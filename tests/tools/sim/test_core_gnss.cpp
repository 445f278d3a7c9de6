// GNSS model end to end: the recording's fixes, decoded by the replay driver, carry
// errors whose covariance is uere^2 (H^T H)^-1 for the sky the GSV sentences describe.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <map>
#include <numbers>

#include <GeographicLib/LocalCartesian.hpp>

#include "core_support.hpp"
#include "drivers/replay/replay_source.hpp"
#include "tools/sim/core_gnss.hpp"
#include "tools/sim/simulate.hpp"

namespace seampos::sim {
namespace {

struct Collect final : hal::MeasurementSink {
    std::vector<hal::GnssFix> fixes;
    std::vector<hal::GnssSky> skies;
    std::vector<hal::PpsEdge> pps;
    void on_measurement(const hal::Measurement& m) override {
        if (const auto* f = std::get_if<hal::GnssFix>(&m)) fixes.push_back(*f);
        if (const auto* s = std::get_if<hal::GnssSky>(&m)) skies.push_back(*s);
        if (const auto* p = std::get_if<hal::PpsEdge>(&m)) pps.push_back(*p);
    }
};

Collect replay_device(const std::filesystem::path& dir, const std::string& device) {
    Collect c;
    drivers::replay::ReplaySource src(dir, {.rate = 1.0, .fast = true, .device = device, .max_records_per_wake = 1024}, c);
    EXPECT_TRUE(src.bad_lines().empty());
    src.start(hal::mono_from_ns(0));
    while (!src.finished()) src.on_wake(hal::mono_from_ns(0));
    return c;
}

// A static phone in open sky and one walking into a hall without GNSS; short
// correlation time so the epochs are nearly independent samples.
const char* kScenario = R"(
duration_s = 2000
seed = 11
[[device]]
id = "still"
sources = ["gnss"]
position = [50.0, -3.0]
height_m = 1.0
[[device]]
id = "inside"
sources = ["gnss"]
motion = "waypoints"
waypoints = [[-30.0, 0.0], [0.0, 0.0]]
speed_mps = 1.0
[[zone]]
name = "hall"
polygon = [[-10.5, -10], [10, -10], [10, 10], [-10.5, 10]]
[gnss]
satellites = 9
[gnss.zone.outdoor]
uere_m = 2.0
tau_s = 0.05
)";

class GnssRecording : public ::testing::Test {
protected:
    static void SetUpTestSuite() {
        dir_ = new test::ScratchDir;
        scenario_ = new Scenario(parse_scenario(kScenario, "gnss-test.toml"));
        simulate(*scenario_, {}, dir_->path() / "rec");
    }
    static void TearDownTestSuite() {
        delete scenario_;
        delete dir_;
    }
    static std::filesystem::path rec() { return dir_->path() / "rec"; }
    static test::ScratchDir* dir_;
    static Scenario* scenario_;
};
test::ScratchDir* GnssRecording::dir_ = nullptr;
Scenario* GnssRecording::scenario_ = nullptr;

TEST_F(GnssRecording, InjectedErrorCovarianceIsUereSquaredTimesCofactor) {
    const Collect c = replay_device(rec(), "still");
    ASSERT_EQ(c.fixes.size(), 2001U);  // one per second, both ends included, every one decodable
    ASSERT_FALSE(c.skies.empty());
    const auto& o = scenario_->origin;
    const GeographicLib::LocalCartesian frame(o.lat_deg, o.lon_deg, o.h_m);
    const Eigen::Vector3d truth(50.0, -3.0, 1.0);
    Eigen::Matrix3d sample = Eigen::Matrix3d::Zero();
    Eigen::Matrix3d model = Eigen::Matrix3d::Zero();
    double nees = 0.0;
    std::size_t sky = 0;
    for (const auto& f : c.fixes) {
        ASSERT_TRUE(f.lat_deg && f.lon_deg && f.alt_msl_m && f.geoid_sep_m && f.hdop && f.errors);
        // The geometry from the GSV of this epoch (skies arrive with the fixes, in order).
        while (sky + 1 < c.skies.size() && c.skies[sky + 1].t_utc <= f.t_utc) ++sky;
        std::vector<tools::nmea::SkySat> sats;
        for (const auto& s : c.skies[sky].satellites) {
            sats.push_back({s.prn, static_cast<int>(*s.elevation_deg), static_cast<int>(*s.azimuth_deg), 0});
        }
        const auto h = geometry_matrix(sats);
        const Eigen::Matrix4d q = (h.transpose() * h).inverse();
        const Eigen::Matrix3d cov = 4.0 * q.topLeftCorner<3, 3>();  // uere 2 m
        EXPECT_NEAR(*f.hdop, std::sqrt(q(0, 0) + q(1, 1)), 0.006);
        EXPECT_NEAR(*f.errors->std_lat_m, 2.0 * std::sqrt(q(1, 1)), 0.051);
        EXPECT_NEAR(*f.errors->std_lon_m, 2.0 * std::sqrt(q(0, 0)), 0.051);
        Eigen::Vector3d enu;
        frame.Forward(*f.lat_deg, *f.lon_deg, *f.alt_msl_m + *f.geoid_sep_m, enu.x(), enu.y(), enu.z());
        const Eigen::Vector3d e = enu - truth;
        sample += e * e.transpose();
        model += cov;
        nees += e.dot(cov.inverse() * e);
    }
    const double n = static_cast<double>(c.fixes.size());
    sample /= n;
    model /= n;
    nees /= n;
    // 3-dof chi-square: mean 3, std of the mean sqrt(6/n) = 0.055 for independent epochs.
    EXPECT_NEAR(nees, 3.0, 0.3);
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(sample(i, i) / model(i, i), 1.0, 0.15) << "axis " << i;
    EXPECT_NEAR(sample(0, 1), model(0, 1), 0.15 * std::sqrt(model(0, 0) * model(1, 1)));
}

TEST_F(GnssRecording, PpsEveryUtcSecondOnTheDeviceClock) {
    const Collect c = replay_device(rec(), "still");
    ASSERT_EQ(c.pps.size(), 2001U);
    const World w(*scenario_, scenario_->seed);
    for (std::size_t k = 0; k < c.pps.size(); k += 97) {
        const auto expected = w.mono_ns(0, static_cast<std::int64_t>(k) * 1'000'000'000);
        EXPECT_NEAR(static_cast<double>(hal::to_ns(c.pps[k].t_assert) - expected), 0.0, 200.0);  // 20 ns jitter
    }
}

TEST_F(GnssRecording, NoFixAndNoPpsInAZoneWithoutGnss) {
    const Collect c = replay_device(rec(), "inside");
    std::size_t with_position = 0;
    for (const auto& f : c.fixes) with_position += f.lat_deg.has_value() ? 1 : 0;
    // Outdoors until x = -10.5 m at 1 m/s: fixes at t = 0..19 s, then inside the hall for good.
    EXPECT_EQ(with_position, 20U);
    EXPECT_EQ(c.pps.size(), 20U);
    EXPECT_GE(c.fixes.size(), 1990U);  // the no-fix epochs still come, with time
}

TEST(GnssModel, RealisticUereGrowsNearWalls) {
    Scenario s = parse_scenario(R"(
[[wall]]
a = [0, -50]
b = [0, 50]
[[device]]
id = "d"
position = [0, 0]
)", "r.toml");
    const World w(s, 1);
    DeviceState far;
    far.position_m = {100, 0, 0};
    DeviceState near = far;
    near.position_m = {1, 0, 0};
    EXPECT_DOUBLE_EQ(zone_model(w, ErrorModel::Thesis, near).uere_m, 1.5);
    EXPECT_DOUBLE_EQ(zone_model(w, ErrorModel::Realistic, far).uere_m, 3.0);
    EXPECT_NEAR(zone_model(w, ErrorModel::Realistic, near).uere_m, 3.0 + 6.0 * (1.0 - 1.0 / 30.0), 1e-12);
    DeviceState inside = far;
    inside.zone = "cellar";
    EXPECT_FALSE(zone_model(w, ErrorModel::Thesis, inside).available);
}

TEST(GnssModel, EpochStatisticsOfAKnownCofactor) {
    Eigen::Matrix4d q = Eigen::Matrix4d::Identity();
    q(0, 0) = 4.0;  // east variance 4, north 1: major axis east (90 deg from north)
    const auto e = epoch_statistics(q, 1.5);
    EXPECT_NEAR(e.hdop, std::sqrt(5.0), 1e-12);
    EXPECT_NEAR(e.sigmas.major_m, 3.0, 1e-12);
    EXPECT_NEAR(e.sigmas.minor_m, 1.5, 1e-12);
    EXPECT_NEAR(e.sigmas.orientation_deg, 90.0, 1e-9);
    EXPECT_NEAR(e.sigmas.lon_m, 3.0, 1e-12);
}

}  // namespace
}  // namespace seampos::sim
