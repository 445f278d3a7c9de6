// World model: zones, wall counts, COST-231 path loss against hand calculation,
// motion legs, turn-rate-limited heading, device clocks.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "core_support.hpp"
#include "tools/sim/world.hpp"

namespace seampos::sim {
namespace {

Scenario sils() { return load_scenario(test::bundled_scenarios() / "sils-piconet.toml"); }

TEST(WorldGeometry, ZonesOfTheSilsBuilding) {
    const World w(sils(), 1);
    EXPECT_EQ(w.zone_at({-40.0, 0.0}), "outdoor");
    EXPECT_EQ(w.zone_at({-16.0, 0.0}), "1-wall");
    EXPECT_EQ(w.zone_at({-9.0, 0.0}), "2-walls");
    EXPECT_EQ(w.zone_at({0.0, 0.0}), "3-walls");
    EXPECT_EQ(w.zone_at({19.9, 14.9}), "1-wall");
    EXPECT_EQ(w.zone_at({20.1, 0.0}), "outdoor");
}

TEST(WorldGeometry, WallCountsFromOutsideMatchTheZoneNames) {
    const World w(sils(), 1);
    const Eigen::Vector2d outside(-40.0, 3.0);
    const struct {
        Eigen::Vector2d p;
        int thick, thin;
    } cases[] = {{{-16.0, 0.0}, 1, 0}, {{-9.0, 0.0}, 1, 1}, {{0.0, 0.0}, 1, 2}, {{-50.0, 10.0}, 0, 0}};
    for (const auto& c : cases) {
        const WallCount n = w.walls_between(outside, c.p);
        EXPECT_EQ(n.thick, c.thick) << c.p.transpose();
        EXPECT_EQ(n.thin, c.thin) << c.p.transpose();
    }
    // Straight through the building: both outer walls and all four thin ones.
    const WallCount through = w.walls_between({-40.0, 1.0}, {40.0, 1.0});
    EXPECT_EQ(through.thick, 2);
    EXPECT_EQ(through.thin, 4);
    // Through a corner where two walls meet counts one wall, not two.
    const WallCount corner = w.walls_between({-30.0, -25.0}, {-10.0, -5.0});  // crosses (-20,-15)
    EXPECT_EQ(corner.thick, 1);
}

TEST(WorldGeometry, PathLossIsCost231ByHand) {
    const World w(sils(), 1);
    // Free space, 10 m at 2440 MHz: 20 log10(0.01) + 20 log10(2440) + 32.44.
    const double fs10 = -40.0 + 20.0 * std::log10(2440.0) + 32.44;
    EXPECT_NEAR(w.path_loss_db({-50, 0, 1}, {-50, 10, 1}, 2440.0), fs10, 1e-9);
    EXPECT_NEAR(fs10, 60.1874, 1e-3);
    // Below 1 m the distance is held at 1 m.
    EXPECT_NEAR(w.path_loss_db({-50, 0, 1}, {-50, 0.2, 1}, 2440.0), 20.0 * std::log10(2440.0) - 60.0 + 32.44, 1e-9);
    // Into the 3-wall zone: L_FS + L_c + 1 x 6.9 + 2 x 3.4 (thesis eq 5.1 values).
    const Eigen::Vector3d a(-40, 0, 1), b(0, 0, 1);
    const double expected = 20.0 * std::log10(0.040) + 20.0 * std::log10(2440.0) + 32.44 + 40.0 + 6.9 + 2 * 3.4;
    EXPECT_NEAR(w.path_loss_db(a, b, 2440.0), expected, 1e-9);
}

Scenario walker(const std::string& motion_keys) {
    return parse_scenario("duration_s = 100\n[[device]]\nid = \"w\"\nheight_m = 1.5\n" + motion_keys, "w.toml");
}

constexpr std::int64_t kS = 1'000'000'000;

TEST(WorldMotion, WaypointsPausesAndStart) {
    const World w(walker("motion='waypoints'\nwaypoints=[[0,0],[10,0],[10,10]]\npause_s=[0,5,0]\n"
                         "speed_mps=2\nstart_s=3\n"),
                  1);
    EXPECT_TRUE(w.state(0, 2 * kS).position_m.isApprox(Eigen::Vector3d(0, 0, 1.5)));
    EXPECT_FALSE(w.state(0, 2 * kS).walking);
    const auto s = w.state(0, 5 * kS);  // 2 s into the first leg at 2 m/s
    EXPECT_NEAR(s.position_m.x(), 4.0, 1e-9);
    EXPECT_TRUE(s.walking);
    EXPECT_NEAR(s.velocity_mps.x(), 2.0, 1e-9);
    EXPECT_NEAR(s.heading_rad, 0.0, 1e-9);
    EXPECT_NEAR(w.state(0, 10 * kS).position_m.x(), 10.0, 1e-9);  // pausing at (10, 0) from 8 s to 13 s
    EXPECT_FALSE(w.state(0, 10 * kS).walking);
    const auto turning = w.state(0, 13 * kS + kS / 2);  // turning left towards north at the max rate
    EXPECT_NEAR(turning.turn_rate_radps, World::kMaxTurnRateRadps, 1e-12);
    EXPECT_NEAR(turning.heading_rad, 0.5 * World::kMaxTurnRateRadps, 1e-9);
    EXPECT_NEAR(w.state(0, 15 * kS).heading_rad, std::numbers::pi / 2, 1e-9);  // turn done after 1 s
    EXPECT_NEAR(w.state(0, 15 * kS).turn_rate_radps, 0.0, 1e-12);
    EXPECT_NEAR(w.state(0, 90 * kS).position_m.y(), 10.0, 1e-9);  // stays at the end
}

TEST(WorldMotion, LoopsAndRandomStaysInTheBox) {
    const World loop(walker("motion='waypoints'\nwaypoints=[[0,0],[10,0]]\nloop=true\nspeed_mps=1\n"), 1);
    EXPECT_NEAR(loop.state(0, 25 * kS).position_m.x(), 5.0, 1e-9);  // 0->10->0->(5)
    const World random(walker("motion='random'\nbox_min=[-5,-5]\nbox_max=[5,5]\nspeed_mps=1.3\n"), 9);
    double moved = 0.0;
    Eigen::Vector3d last = random.state(0, 0).position_m;
    for (std::int64_t t = 0; t <= 100 * kS; t += kS / 10) {
        const auto s = random.state(0, t);
        EXPECT_LE(std::fabs(s.position_m.x()), 5.0);
        EXPECT_LE(std::fabs(s.position_m.y()), 5.0);
        EXPECT_LE(std::fabs(s.turn_rate_radps), World::kMaxTurnRateRadps + 1e-12);
        moved += (s.position_m - last).norm();
        last = s.position_m;
    }
    EXPECT_NEAR(moved, 130.0, 1.0);
    const World other(walker("motion='random'\nbox_min=[-5,-5]\nbox_max=[5,5]\nspeed_mps=1.3\n"), 10);
    EXPECT_FALSE(other.state(0, 50 * kS).position_m.isApprox(random.state(0, 50 * kS).position_m));
}

TEST(WorldClock, GeneratedOrGivenDriftAndInverse) {
    const World gen(walker("position=[0,0]\n"), 3);
    const double drift = gen.device(0).clock_drift_ppm;
    EXPECT_NE(drift, 0.0);
    EXPECT_LE(std::fabs(drift), 20.0);
    EXPECT_GE(gen.device(0).mono_start_ns, 3600 * kS);
    const std::int64_t t = 77 * kS + 123;
    EXPECT_NEAR(static_cast<double>(gen.mono_ns(0, t) - gen.mono_ns(0, 0)),
                static_cast<double>(t) * (1.0 + drift * 1e-6), 1.0);
    EXPECT_EQ(gen.true_from_mono_ns(0, gen.mono_ns(0, t)), t);
    const World given(walker("position=[0,0]\nclock_drift_ppm=0\nmono_start_ns=5000\n"), 3);
    EXPECT_EQ(given.mono_ns(0, 10 * kS), 5000 + 10 * kS);  // 0 ppm given means exactly 0
}

}  // namespace
}  // namespace seampos::sim
