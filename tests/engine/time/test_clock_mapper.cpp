// ClockMapper on seeded synthetic PPS + NMEA: honesty of the reported sigma,
// steady-state error against the PPS jitter, NMEA-only fallback and the switch
// to PPS. Each case prints its measured figures ([time-figures] lines).
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "clock_sim.hpp"
#include "engine/time/clock_mapper.hpp"

namespace seampos::engine {
namespace {

using test::ClockSim;
using test::Score;
using test::SimConfig;

using test::config_for;

// Pooled over seeded runs: the share within 3 sigma (99.73 % for a Gaussian)
// and the mean 1-dof NEES (1 for an honest filter; 0.7-1.4 catches a sigma
// misstated by 20 % either way).
void expect_honest(const Score& s) {
    ASSERT_GT(s.n, 1000);
    EXPECT_GE(s.share_3sigma(), 0.99);
    EXPECT_GT(s.mean_nees(), 0.7);
    EXPECT_LT(s.mean_nees(), 1.4);
}

// One run alone: its epochs share their error, so only a looser check holds.
void expect_honest_single(const Score& s) {
    ASSERT_GT(s.n, 100);
    EXPECT_GE(s.share_3sigma(), 0.95);
    EXPECT_LT(s.mean_nees(), 3.0);
}

constexpr int kSeeds = 10;

struct PpsCase {
    const char* name;
    double jitter_ns;
    double rate_ppm;
};

class PpsSteadyState : public ::testing::TestWithParam<PpsCase> {};

TEST_P(PpsSteadyState, HonestAndWithinTwiceTheJitter) {
    const PpsCase& pc = GetParam();
    const auto make = [&](std::uint64_t seed) {
        SimConfig sc;
        sc.seed = seed;
        sc.pps_jitter_ns = pc.jitter_ns;
        sc.rate_ppm = pc.rate_ppm;
        return sc;
    };
    const Score s = test::run_seeds(kSeeds, 11, make, [&] { return ClockMapper(config_for(pc.jitter_ns)); });
    test::print_figures(std::string(pc.name) + ", 10 x 600 s", pc.jitter_ns, s);
    expect_honest(s);
    EXPECT_LE(s.rms_ns(), 2.0 * pc.jitter_ns);

    // One run in detail: rate against the simulated one, and the counters.
    const ClockSim sim(make(11));
    ClockMapper mapper(config_for(pc.jitter_ns));
    test::run_and_score(sim, mapper);
    const auto m = mapper.mapping();
    ASSERT_TRUE(m);
    EXPECT_EQ(m->quality, TimeQuality::Pps);
    EXPECT_NEAR(m->rate_ppb, sim.final_rate_ppb(), 4.0 * m->sigma_rate_ppb);
    EXPECT_NEAR(m->rate_ppb, pc.rate_ppm * 1e3, 100.0);
    EXPECT_LE(mapper.counters().gated, 1U);  // a 4-sigma gate rejects ~6e-5 of good edges
    EXPECT_EQ(mapper.counters().labels_inconsistent, 0U);
    EXPECT_EQ(mapper.counters().edges_missing, 0U);
    EXPECT_EQ(mapper.counters().edges, 600U);
}

INSTANTIATE_TEST_SUITE_P(Jitter, PpsSteadyState,
                         ::testing::Values(PpsCase{"pps 20 ns, +50 ppm", 20.0, 50.0},
                                           PpsCase{"pps 20 ns, -50 ppm", 20.0, -50.0},
                                           PpsCase{"pps 1 us, +50 ppm", 1000.0, 50.0},
                                           PpsCase{"pps 1 us, -50 ppm", 1000.0, -50.0}));

TEST(ClockMapperNmea, NmeaOnlyErrorInsideItsLargeSigma) {
    for (std::uint64_t seed : {21U, 22U}) {
        SimConfig sc;
        sc.seed = seed;
        sc.pps_from_s = 1'000'000;  // never
        sc.latency_mean_ns = 140e6;  // the mapper assumes 100 ms: a 40 ms bias it cannot see
        sc.latency_jitter_ns = 20e6;
        const ClockSim sim(sc);
        ClockMapper mapper;
        const Score s = test::run_and_score(sim, mapper, {.converged_after_s = 10});
        test::print_figures("nmea only, latency 140 +- 20 ms, seed " + std::to_string(seed), 20e6, s);
        const auto m = mapper.mapping();
        ASSERT_TRUE(m);
        EXPECT_EQ(m->quality, TimeQuality::Nmea);
        EXPECT_EQ(s.within_3sigma, s.n);
        EXPECT_LT(s.rms_ns(), s.mean_sigma_ns());
        EXPECT_GT(s.mean_sigma_ns(), 40e6);  // it does not pretend to know the latency
        EXPECT_GT(s.rms_ns(), 20e6);         // and the latency bias really is there
        EXPECT_EQ(mapper.counters().edges, 0U);
    }
}

TEST(ClockMapperNmea, SwitchesToPpsQualityWhenEdgesArrive) {
    SimConfig sc;
    sc.seed = 31;
    sc.pps_from_s = 60;
    sc.pps_jitter_ns = 20.0;
    const ClockSim sim(sc);
    ClockMapper mapper(config_for(20.0));
    std::optional<TimeQuality> before;
    for (const auto& ev : sim.events()) {
        if (ev.t_mono_ns > sim.second_mono_ns()[59] && !before) before = mapper.mapping()->quality;
        if (ev.is_pps) {
            mapper.on_pps({"sim", hal::mono_from_ns(ev.t_mono_ns), 0});
        } else {
            mapper.on_gnss_time(hal::mono_from_ns(ev.t_mono_ns), hal::utc_from_ns(ev.t_utc_ns));
        }
    }
    ASSERT_TRUE(before);
    EXPECT_EQ(*before, TimeQuality::Nmea);
    const auto m = mapper.mapping();
    ASSERT_TRUE(m);
    EXPECT_EQ(m->quality, TimeQuality::Pps);
    EXPECT_LT(m->sigma_ns, 100.0);

    const auto make = [](std::uint64_t seed) {
        SimConfig c;
        c.seed = seed;
        c.pps_from_s = 60;
        c.pps_jitter_ns = 20.0;
        return c;
    };
    const Score s = test::run_seeds(kSeeds, 31, make, [] { return ClockMapper(config_for(20.0)); },
                                    {.converged_after_s = 90});
    test::print_figures("nmea 60 s, then pps 20 ns", 20.0, s);
    expect_honest(s);
    EXPECT_LE(s.rms_ns(), 40.0);
}

TEST(ClockMapperNmea, FollowingEdgeConvention) {
    SimConfig sc;
    sc.seed = 41;
    sc.nmea_before_edge = true;
    sc.latency_mean_ns = 400e6;  // sent 0.6 s before the edge it names
    sc.pps_jitter_ns = 1000.0;
    const ClockSim sim(sc);
    ClockMapperConfig c = config_for(1000.0);
    c.labelling = PpsLabelling::NmeaNamesFollowingEdge;
    c.nmea_latency_mean_ns = -600'000'000;
    ClockMapper mapper(c);
    const Score s = test::run_and_score(sim, mapper);
    test::print_figures("nmea names following edge, 1 us", 1000.0, s);
    expect_honest_single(s);
    EXPECT_LE(s.rms_ns(), 2000.0);
    EXPECT_EQ(mapper.counters().labels_inconsistent, 0U);

    // Read with the default convention, the same stream is one second off throughout.
    ClockMapper wrong(config_for(1000.0));
    const Score w = test::run_and_score(sim, wrong);
    EXPECT_NEAR(w.rms_ns(), 1e9, 1e6);
}

TEST(ClockMapperPps, ExtrapolationAfterPpsLossStaysHonest) {
    const auto make = [](std::uint64_t seed) {
        SimConfig sc;
        sc.seed = seed;
        sc.seconds = 1500;
        sc.pps_until_s = 300;
        sc.pps_jitter_ns = 1000.0;
        return sc;
    };
    const Score s = test::run_seeds(kSeeds, 51, make, [] { return ClockMapper(config_for(1000.0)); },
                                    {.converged_after_s = 310});
    test::print_figures("pps lost after 300 s, 1200 s coast", 1000.0, s);
    expect_honest(s);

    const ClockSim sim(make(51));
    ClockMapper mapper(config_for(1000.0));
    test::run_and_score(sim, mapper);
    const auto m = mapper.mapping();
    ASSERT_TRUE(m);
    EXPECT_EQ(m->quality, TimeQuality::Pps);  // still far better than NMEA alone
    EXPECT_GT(m->sigma_ns, 1000.0);           // but it says it has been coasting
}

TEST(ClockMapperPps, DeterministicBitForBit) {
    SimConfig sc;
    sc.seed = 61;
    sc.seconds = 120;
    const ClockSim sim(sc);
    ClockMapper a(config_for(20.0));
    ClockMapper b(config_for(20.0));
    test::run_and_score(sim, a);
    test::run_and_score(sim, b);
    const auto ma = a.mapping();
    const auto mb = b.mapping();
    ASSERT_TRUE(ma && mb);
    EXPECT_EQ(ma->offset_ns, mb->offset_ns);
    EXPECT_EQ(ma->frac_ns, mb->frac_ns);
    EXPECT_EQ(ma->rate_ppb, mb->rate_ppb);
    EXPECT_EQ(ma->sigma_ns, mb->sigma_ns);
}

TEST(ClockMapperPps, NoiselessClockMapsToTheNanosecondFarFromEpoch) {
    SimConfig sc;
    sc.seed = 71;
    sc.seconds = 200;
    sc.noise = {0.0, 0.0};
    sc.pps_jitter_ns = 0.0;
    sc.rate_ppm = 0.0;
    sc.mono0_ns = std::int64_t{40} * 86'400 * hal::kNsPerSecond;  // 40 days of uptime
    sc.utc0_s = test::posix_s(2099, 12, 31, 23, 0, 0);
    const ClockSim sim(sc);
    ClockMapperConfig c = config_for(1.0);
    c.noise = {1e-24, 1e-26};
    ClockMapper mapper(c);
    const Score s = test::run_and_score(sim, mapper);
    EXPECT_LT(s.max_abs_err_ns, 2.0);
}

}  // namespace
}  // namespace seampos::engine
