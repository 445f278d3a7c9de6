#include <gtest/gtest.h>

#include <cstring>
#include <random>
#include <vector>

#include "engine/engine.hpp"

using namespace seampos;

namespace {

std::vector<hal::Measurement> walk(std::uint64_t seed) {
    std::mt19937_64 rng(seed);
    std::normal_distribution<double> noise(0.0, 1e-5);
    std::vector<hal::Measurement> out;
    for (int i = 0; i < 50; ++i) {
        hal::GnssFix g;
        g.device = "dev0";
        g.t_rx = hal::mono_from_ns(1'000'000'000LL * (i + 1));
        g.mode = i < 3 ? hal::FixMode::NoFix : hal::FixMode::Fix3D;
        g.lat_deg = 52.0 + 1e-5 * i + noise(rng);
        g.lon_deg = -1.0 + noise(rng);
        g.alt_msl_m = 80.0;
        g.geoid_sep_m = 47.0;
        g.hdop = 1.2;
        out.emplace_back(g);
        out.emplace_back(hal::PpsEdge{"dev0", g.t_rx, static_cast<std::uint64_t>(i)});
    }
    return out;
}

}  // namespace

TEST(Engine, FirstGoodFixAnchorsTheFrame) {
    engine::Engine e({});
    std::optional<engine::Fix> first;
    for (const auto& m : walk(1)) {
        auto f = e.on_measurement(m);
        if (f && !first) first = f;
    }
    ASSERT_TRUE(first);
    EXPECT_LT(first->enu_m.norm(), 1e-6);
    EXPECT_EQ(e.counters().fixes, 47u);
    EXPECT_EQ(e.counters().gnss_without_position, 3u);
    EXPECT_EQ(e.counters().measurements, 100u);
}

TEST(Engine, ConfiguredOriginIsUsed) {
    engine::EngineConfig config;
    config.origin = engine::Geodetic{52.0, -1.0, 127.0};
    engine::Engine e(config);
    std::optional<engine::Fix> last;
    for (const auto& m : walk(2)) {
        if (auto f = e.on_measurement(m)) last = f;
    }
    ASSERT_TRUE(last);
    EXPECT_NEAR(last->enu_m.y(), 49 * 1.113, 1.0);
}

TEST(Engine, IsDeterministicBitForBit) {
    auto run = [] {
        engine::Engine e({});
        std::vector<double> values;
        for (const auto& m : walk(3)) {
            if (auto f = e.on_measurement(m)) {
                values.insert(values.end(), f->enu_m.data(), f->enu_m.data() + 3);
                values.insert(values.end(), f->cov_enu_m2.data(), f->cov_enu_m2.data() + 9);
            }
        }
        return values;
    };
    const auto a = run();
    const auto b = run();
    ASSERT_EQ(a.size(), b.size());
    EXPECT_EQ(std::memcmp(a.data(), b.data(), a.size() * sizeof(double)), 0);
}
