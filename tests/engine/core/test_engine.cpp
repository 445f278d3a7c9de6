#include <gtest/gtest.h>

#include <cmath>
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
        auto f = e.on_measurement(m).published;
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
        if (auto f = e.on_measurement(m).published) last = f;
    }
    ASSERT_TRUE(last);
    EXPECT_NEAR(last->enu_m.y(), 49 * 1.113, 1.0);
}

TEST(Engine, IsDeterministicBitForBit) {
    auto run = [] {
        engine::Engine e({});
        std::vector<double> values;
        for (const auto& m : walk(3)) {
            if (auto f = e.on_measurement(m).published) {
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

namespace {

// A device whose CLOCK_MONOTONIC runs fast by drift_ppm against UTC; one epoch a
// second with a PPS edge at the top of the second and a dated NMEA fix after it.
struct ClockScenario {
    std::int64_t utc0_ns = 1'700'000'000'000'000'000;
    std::int64_t mono0_ns = 5'000'000'000'123;
    double drift_ppm = 20.0;
    std::int64_t mono_of(std::int64_t utc_ns) const {
        const std::int64_t dt = utc_ns - utc0_ns;
        return mono0_ns + dt + std::llround(static_cast<double>(dt) * drift_ppm * 1e-6);
    }
    hal::GnssFix epoch(int k, std::int64_t latency_ns) const {
        hal::GnssFix g;
        g.device = "dev0";
        const std::int64_t utc = utc0_ns + k * hal::kNsPerSecond;
        g.t_rx = hal::mono_from_ns(mono_of(utc + latency_ns));
        g.t_utc = hal::utc_from_ns(utc);
        g.mode = hal::FixMode::Fix3D;
        g.lat_deg = 52.0;
        g.lon_deg = -1.0;
        g.alt_msl_m = 80.0;
        g.hdop = 1.0;
        return g;
    }
    hal::PpsEdge edge(int k) const {
        return {"dev0", hal::mono_from_ns(mono_of(utc0_ns + k * hal::kNsPerSecond)),
                static_cast<std::uint64_t>(k + 1)};
    }
};

}  // namespace

TEST(EngineClock, PpsAndNmeaGiveAPpsMappingWithTheInjectedOffsetAndRate) {
    const ClockScenario s;
    engine::Engine e({});
    EXPECT_EQ(e.clock("dev0"), nullptr);
    for (int k = 0; k < 120; ++k) {
        e.on_measurement(s.edge(k));
        e.on_measurement(s.epoch(k, 120'000'000));
        if (k == 0) {
            ASSERT_NE(e.clock("dev0"), nullptr);
        }
    }
    const auto m = e.clock_mapping("dev0");
    ASSERT_TRUE(m);
    EXPECT_EQ(m->quality, engine::TimeQuality::Pps);
    // The truth at the mapper's reference time, from the scenario's own clock model.
    const double t_ref = static_cast<double>(hal::to_ns(m->t_ref));
    const double utc_true = static_cast<double>(s.utc0_ns) +
                            (t_ref - static_cast<double>(s.mono0_ns)) / (1.0 + s.drift_ppm * 1e-6);
    const double offset_true = utc_true - t_ref;
    const double offset = static_cast<double>(m->offset_ns) + m->frac_ns;
    EXPECT_GT(m->sigma_ns, 0.0);
    EXPECT_LT(m->sigma_ns, 1000.0);  // PPS quality: well under the default 1 µs edge jitter
    EXPECT_NEAR(offset, offset_true, 3.0 * m->sigma_ns + 1.0);
    const double rate_true = (1.0 / (1.0 + s.drift_ppm * 1e-6) - 1.0) * 1e9;
    EXPECT_NEAR(m->rate_ppb, rate_true, 3.0 * m->sigma_rate_ppb + 0.5);
    EXPECT_EQ(e.clock("dev0")->counters().edges, 120u);
    EXPECT_EQ(e.clock("dev0")->counters().nmea, 120u);
}

TEST(EngineClock, NmeaAloneGivesAnNmeaMappingAndUndatedEpochsAreCounted) {
    const ClockScenario s;
    engine::EngineConfig config;
    config.time.nmea_latency_mean_ns = 120'000'000;
    engine::Engine e(config);
    for (int k = 0; k < 30; ++k) e.on_measurement(s.epoch(k, 120'000'000));
    hal::GnssFix undated = s.epoch(30, 120'000'000);
    undated.t_utc.reset();
    e.on_measurement(undated);
    const auto m = e.clock_mapping("dev0");
    ASSERT_TRUE(m);
    EXPECT_EQ(m->quality, engine::TimeQuality::Nmea);
    const double t_ref = static_cast<double>(hal::to_ns(m->t_ref));
    const double utc_true = static_cast<double>(s.utc0_ns) +
                            (t_ref - static_cast<double>(s.mono0_ns)) / (1.0 + s.drift_ppm * 1e-6);
    EXPECT_NEAR(static_cast<double>(m->offset_ns) + m->frac_ns, utc_true - t_ref, 3.0 * m->sigma_ns);
    EXPECT_EQ(e.counters().gnss_without_time, 1u);
    // Another device's PPS does not touch dev0's mapper.
    e.on_measurement(hal::PpsEdge{"dev1", hal::mono_from_ns(s.mono0_ns), 1});
    EXPECT_EQ(e.clocks().size(), 2u);
    EXPECT_EQ(e.clock("dev0")->counters().edges, 0u);
}

TEST(EngineClock, ClockMappingIsDeterministicBitForBit) {
    auto run = [] {
        const ClockScenario s;
        engine::Engine e({});
        for (int k = 0; k < 40; ++k) {
            e.on_measurement(s.edge(k));
            e.on_measurement(s.epoch(k, 90'000'000 + 7'000'000 * (k % 3)));
        }
        const auto m = e.clock_mapping("dev0");
        return std::vector<double>{static_cast<double>(m->offset_ns), m->frac_ns, m->rate_ppb, m->sigma_ns};
    };
    const auto a = run();
    const auto b = run();
    EXPECT_EQ(std::memcmp(a.data(), b.data(), a.size() * sizeof(double)), 0);
}
