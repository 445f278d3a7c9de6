// ClockMapper on the awkward events: missing, doubled and outlying edges, leap
// seconds, a suspend that stops CLOCK_MONOTONIC, and implausible input.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <set>

#include "clock_sim.hpp"
#include "engine/time/clock_mapper.hpp"

namespace seampos::engine {
namespace {

using test::ClockSim;
using test::Score;
using test::SimConfig;

using test::config_for;

TEST(ClockMapperEvents, MissingEdgesAreCountedAndLabelledByElapsedTime) {
    SimConfig sc;
    sc.seed = 101;
    sc.pps_jitter_ns = 20.0;
    std::mt19937_64 rng(5);
    for (int k = 100; k < 110; ++k) sc.drop_edges.insert(k);      // a 10 s hole
    for (int k = 200; k < 260; ++k) sc.drop_edges.insert(k);      // a minute
    for (int k = 40; k < 590; ++k) {
        if (rng() % 20 == 0) sc.drop_edges.insert(k);             // and about 5 % at random
    }
    const ClockSim sim(sc);
    ClockMapper mapper(config_for(20.0));
    const Score s = test::run_and_score(sim, mapper);
    test::print_figures("missing edges (" + std::to_string(sc.drop_edges.size()) + ")", 20.0, s);
    EXPECT_EQ(mapper.counters().edges_missing, sc.drop_edges.size());
    EXPECT_EQ(mapper.counters().labels_inconsistent, 0U);
    EXPECT_GE(s.share_3sigma(), 0.97);  // one run: see the pooled honesty tests
    EXPECT_LE(s.rms_ns(), 40.0);
}

TEST(ClockMapperEvents, DoubledEdgesAreDroppedAndCounted) {
    SimConfig sc;
    sc.seed = 102;
    sc.pps_jitter_ns = 20.0;
    std::mt19937_64 rng(6);
    for (int k = 5; k < 590; k += 17) {
        sc.doubled_after_ns[k] = 1e3 + static_cast<double>(rng() % 400'000'000);  // 1 µs .. 0.4 s
    }
    const ClockSim sim(sc);
    ClockMapper mapper(config_for(20.0));
    const Score s = test::run_and_score(sim, mapper);
    test::print_figures("doubled edges", 20.0, s);
    EXPECT_EQ(mapper.counters().edges_doubled, sc.doubled_after_ns.size());
    EXPECT_EQ(mapper.counters().gated, 0U);
    EXPECT_GE(s.share_3sigma(), 0.97);  // one run: see the pooled honesty tests
    EXPECT_LE(s.rms_ns(), 40.0);
}

TEST(ClockMapperEvents, OutlyingEdgesAreGated) {
    SimConfig sc;
    sc.seed = 103;
    sc.pps_jitter_ns = 20.0;
    for (int k = 50; k < 590; k += 23) sc.outlier_ns[k] = (k % 2 ? 1 : -1) * 50e3;  // 50 µs
    const ClockSim sim(sc);
    ClockMapper mapper(config_for(20.0));
    const Score s = test::run_and_score(sim, mapper);
    test::print_figures("outlying edges (50 us)", 20.0, s);
    EXPECT_EQ(mapper.counters().gated, sc.outlier_ns.size());
    EXPECT_EQ(mapper.counters().unlocks, 0U);
    EXPECT_GE(s.share_3sigma(), 0.97);  // one run: see the pooled honesty tests
    EXPECT_LE(s.rms_ns(), 40.0);
}

TEST(ClockMapperEvents, SpuriousEdgeDoesNotHideTheRealOne) {
    SimConfig sc;
    sc.seed = 104;
    sc.pps_jitter_ns = 20.0;
    sc.doubled_after_ns[300] = 0.6e9;  // an extra edge 0.6 s after edge 300, 0.4 s before 301
    const ClockSim sim(sc);
    ClockMapper mapper(config_for(20.0));
    const Score s = test::run_and_score(sim, mapper);
    EXPECT_EQ(mapper.counters().gated, 1U);
    EXPECT_EQ(mapper.counters().edges_doubled, 0U);
    EXPECT_LE(s.rms_ns(), 40.0);
}

// 2016-12-31 had a positive leap second: 23:59:59, 23:59:60, 00:00:00. The NMEA
// says 235960, which POSIX (and the NMEA decoder) writes as the next 00:00:00,
// so the label repeats: the mapping steps back one second at the 00:00:00 edge.
TEST(ClockMapperEvents, PositiveLeapSecond) {
    SimConfig sc;
    sc.seed = 105;
    sc.pps_jitter_ns = 20.0;
    sc.utc0_s = test::posix_s(2016, 12, 31, 23, 55, 0);
    const int leap_k = 299;  // 23:59:59 is second 299; 23:59:60 is 300; 00:00:00 is 301
    sc.label_adjust[leap_k + 2] = -1;
    const ClockSim sim(sc);
    ASSERT_EQ(sim.label_s(leap_k + 1), test::posix_s(2016, 12, 31, 23, 59, 60));
    ASSERT_EQ(sim.label_s(leap_k + 2), test::posix_s(2017, 1, 1, 0, 0, 0));
    ClockMapper mapper(config_for(20.0));
    // Until its NMEA time arrives, the 00:00:00 second is mapped one second ahead.
    const Score s = test::run_and_score(sim, mapper, {}, {leap_k + 1, leap_k + 2});
    test::print_figures("positive leap second", 20.0, s);
    EXPECT_EQ(mapper.counters().steps, 1U);
    EXPECT_EQ(mapper.counters().labels_inconsistent, 1U);
    EXPECT_EQ(mapper.counters().gated, 0U);
    EXPECT_GE(s.share_3sigma(), 0.97);  // one run: see the pooled honesty tests
    EXPECT_LE(s.rms_ns(), 40.0);

    const auto m = mapper.mapping();
    ASSERT_TRUE(m && m->last_step);
    EXPECT_EQ(m->last_step->step_ns, -hal::kNsPerSecond);
    // Both sides of the step map on the labels in force there.
    const auto& mono = sim.second_mono_ns();
    for (int k : {leap_k - 1, leap_k, leap_k + 1, leap_k + 2, leap_k + 3}) {
        const std::int64_t mid = mono[static_cast<std::size_t>(k)] + 500'000'000;
        const std::int64_t label_ns = sim.label_s(k) * hal::kNsPerSecond;
        const std::int64_t want = label_ns + std::llround(*sim.truth_utc_rel_ns(mid, label_ns));
        // Mapped from the end of the run, 300 s back: within the reported sigma, not a second off.
        const double sigma = m->sigma_at_ns(hal::mono_from_ns(mid));
        EXPECT_LT(sigma, 1e5);
        EXPECT_NEAR(static_cast<double>(hal::to_ns(m->to_utc(hal::mono_from_ns(mid))) - want), 0.0,
                    4.0 * sigma) << "second " << k;
    }
}

// A negative leap second (never used so far, but allowed): 23:59:58 → 00:00:00.
TEST(ClockMapperEvents, NegativeLeapSecond) {
    SimConfig sc;
    sc.seed = 106;
    sc.pps_jitter_ns = 1000.0;
    sc.utc0_s = test::posix_s(2030, 6, 30, 23, 55, 0);
    sc.label_adjust[299] = +1;  // second 298 is 23:59:58, second 299 is 00:00:00
    const ClockSim sim(sc);
    ASSERT_EQ(sim.label_s(299), test::posix_s(2030, 7, 1, 0, 0, 0));
    ClockMapper mapper(config_for(1000.0));
    const Score s = test::run_and_score(sim, mapper, {}, {298, 299});
    test::print_figures("negative leap second", 1000.0, s);
    EXPECT_EQ(mapper.counters().steps, 1U);
    EXPECT_GE(s.share_3sigma(), 0.97);  // one run: see the pooled honesty tests
    EXPECT_LE(s.rms_ns(), 2000.0);
}

TEST(ClockMapperEvents, LeapSecondWithoutPps) {
    SimConfig sc;
    sc.seed = 107;
    sc.pps_from_s = 1'000'000;
    sc.utc0_s = test::posix_s(2016, 12, 31, 23, 59, 0);
    sc.label_adjust[61] = -1;  // second 59 is 23:59:59, 60 is 23:59:60, 61 is 00:00:00
    const ClockSim sim(sc);
    ClockMapper mapper;
    const Score s = test::run_and_score(sim, mapper, {.converged_after_s = 10}, {60, 61});
    EXPECT_EQ(mapper.counters().steps, 1U);
    EXPECT_EQ(s.within_3sigma, s.n);
}

// A step that is not at a day boundary (a receiver correcting its time) is
// only accepted after it repeats.
TEST(ClockMapperEvents, ReceiverTimeStepNeedsConfirmation) {
    SimConfig sc;
    sc.seed = 108;
    sc.pps_jitter_ns = 20.0;
    sc.utc0_s = test::posix_s(2025, 3, 1, 12, 0, 0);
    sc.label_adjust[200] = 2;
    const ClockSim sim(sc);
    ClockMapper mapper(config_for(20.0));
    std::set<int> skip;
    for (int k = 200; k < 204; ++k) skip.insert(k);
    const Score s = test::run_and_score(sim, mapper, {}, skip);
    EXPECT_EQ(mapper.counters().labels_inconsistent, 3U);
    EXPECT_EQ(mapper.counters().steps, 1U);
    EXPECT_GE(s.share_3sigma(), 0.97);  // one run: see the pooled honesty tests
}

// Suspend stops CLOCK_MONOTONIC while UTC runs on: the old labels no longer
// fit, the edges are gated, the lock is dropped and NMEA relabels them.
TEST(ClockMapperEvents, SuspendUnlocksAndRelabels) {
    SimConfig sc;
    sc.seed = 109;
    sc.pps_jitter_ns = 20.0;
    const ClockSim sim(sc);
    const std::int64_t suspend_at = sim.second_mono_ns()[300] + 700'000'000;
    const std::int64_t slept_ns = 7'300'000'000;
    ClockMapper mapper(config_for(20.0));
    test::Score late;
    for (const auto& ev : sim.events()) {
        if (ev.t_mono_ns >= suspend_at && ev.t_mono_ns < suspend_at + slept_ns) continue;
        const std::int64_t t = ev.t_mono_ns >= suspend_at ? ev.t_mono_ns - slept_ns : ev.t_mono_ns;
        if (ev.is_pps) {
            mapper.on_pps({"sim", hal::mono_from_ns(t), 0});
        } else {
            mapper.on_gnss_time(hal::mono_from_ns(t), hal::utc_from_ns(ev.t_utc_ns));
        }
        if (ev.t_mono_ns < sim.second_mono_ns()[400]) continue;
        const auto m = mapper.mapping();
        ASSERT_TRUE(m);
        const std::int64_t base = hal::to_ns(m->to_utc(hal::mono_from_ns(t)));
        late.add(-*sim.truth_utc_rel_ns(ev.t_mono_ns, base), m->sigma_ns);
    }
    EXPECT_EQ(mapper.counters().unlocks, 1U);
    EXPECT_EQ(mapper.counters().gated, static_cast<std::uint64_t>(mapper.config().unlock_after_gated));
    EXPECT_EQ(mapper.mapping()->quality, TimeQuality::Pps);
    EXPECT_GE(late.share_3sigma(), 0.97);
    EXPECT_LE(late.rms_ns(), 40.0);
}

TEST(ClockMapperEvents, ImplausibleAndOutOfOrderInputIsDroppedAndCounted) {
    ClockMapper mapper;
    const std::int64_t utc = test::posix_s(2025, 1, 1, 0, 0, 0) * hal::kNsPerSecond;
    mapper.on_gnss_time(hal::mono_from_ns(-5), hal::utc_from_ns(utc));
    mapper.on_gnss_time(hal::mono_from_ns(1'000'000'000), hal::utc_from_ns(std::numeric_limits<std::int64_t>::max()));
    mapper.on_gnss_time(hal::mono_from_ns(1'000'000'000), hal::utc_from_ns(std::numeric_limits<std::int64_t>::min()));
    EXPECT_EQ(mapper.on_pps({"x", hal::mono_from_ns(std::numeric_limits<std::int64_t>::max()), 0}),
              MeasurementOutcome::PpsImplausible);
    EXPECT_EQ(mapper.counters().rejected, 4U);
    EXPECT_FALSE(mapper.mapping());

    // Kept until the NMEA time below names it.
    EXPECT_EQ(mapper.on_pps({"x", hal::mono_from_ns(10'000'000'000), 0}), MeasurementOutcome::PpsUnlabelled);
    EXPECT_EQ(mapper.on_pps({"x", hal::mono_from_ns(9'000'000'000), 0}), MeasurementOutcome::PpsOutOfOrder);
    EXPECT_EQ(mapper.counters().edges_out_of_order, 1U);
    mapper.on_gnss_time(hal::mono_from_ns(10'100'000'000), hal::utc_from_ns(utc));
    const auto m = mapper.mapping();
    ASSERT_TRUE(m);
    EXPECT_EQ(m->quality, TimeQuality::Pps);
    EXPECT_EQ(hal::to_ns(m->to_utc(hal::mono_from_ns(10'000'000'000))), utc);
}

}  // namespace
}  // namespace seampos::engine
