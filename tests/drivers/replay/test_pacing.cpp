// Pacing through wake_at()/on_wake() with injected times: no sleeping.
#include <gtest/gtest.h>

#include "drivers/replay/replay_source.hpp"
#include "support.hpp"

namespace seampos {
namespace {

using drivers::replay::ReplayOptions;
using drivers::replay::ReplaySource;
using hal::mono_from_ns;
using test::counter;

constexpr std::int64_t kS = 1'000'000'000;
constexpr std::int64_t kT0 = 50 * kS;           // recorded time of the first record
constexpr std::int64_t kStart = 7'000 * kS;     // the real clock when replay starts

class Pacing : public ::testing::Test {
protected:
    void SetUp() override {
        test::write_file(dir_ / "recording.json",
                         R"({"format":"seampos-recording","version":1,)"
                         R"("devices":[{"id":"d","streams":["gnss.nmea","pps.csv"]}]})");
        // Records at +0, +1 s (pps), +1 s, +2 s, +2.5 s.
        test::write_file(dir_ / "d" / "gnss.nmea",
                         std::to_string(kT0) + " a\n" + std::to_string(kT0 + kS) + " b\n" +
                             std::to_string(kT0 + 2 * kS) + " c\n" +
                             std::to_string(kT0 + 5 * kS / 2) + " d\n");
        test::write_file(dir_ / "d" / "pps.csv", "t_assert_ns,sequence\n" + std::to_string(kT0 + kS) + ",1\n");
    }
    ReplaySource make(ReplayOptions o) { return ReplaySource(dir_.path(), std::move(o), sink_); }
    std::uint64_t emitted(const ReplaySource& s) const { return counter(s.counters(), "records"); }

    test::TempDir dir_;
    test::CollectingSink sink_;
};

TEST_F(Pacing, NothingHappensBeforeStart) {
    auto src = make({.rate = 1.0, .fast = false, .device = "", .max_records_per_wake = 64});
    EXPECT_FALSE(src.wake_at().has_value());
    src.on_wake(mono_from_ns(kStart + 100 * kS));
    EXPECT_TRUE(sink_.all.empty());
    EXPECT_FALSE(src.finished());
    EXPECT_EQ(src.fd(), -1);
}

TEST_F(Pacing, RecordedT0MapsToStartAtRateOne) {
    auto src = make({.rate = 1.0, .fast = false, .device = "", .max_records_per_wake = 64});
    src.start(mono_from_ns(kStart));
    ASSERT_EQ(src.wake_at(), mono_from_ns(kStart));
    src.on_wake(mono_from_ns(kStart));
    EXPECT_EQ(emitted(src), 1u);
    EXPECT_EQ(src.wake_at(), mono_from_ns(kStart + kS));
    src.on_wake(mono_from_ns(kStart + kS - 1));  // early wake: nothing is due yet
    EXPECT_EQ(emitted(src), 1u);
    src.on_wake(mono_from_ns(kStart + kS));  // the PPS edge and line "b" share +1 s
    EXPECT_EQ(emitted(src), 3u);
    EXPECT_EQ(sink_.of<hal::PpsEdge>().size(), 1u);
    EXPECT_EQ(hal::to_ns(sink_.of<hal::PpsEdge>()[0].t_assert), kT0 + kS);  // recorded time
    src.on_wake(mono_from_ns(kStart + 10 * kS));  // a late wake catches up at once
    EXPECT_EQ(emitted(src), 5u);
    EXPECT_TRUE(src.finished());
    EXPECT_FALSE(src.wake_at().has_value());
    EXPECT_EQ(sink_.event_kinds().back(), hal::SourceEvent::Kind::Finished);
}

TEST_F(Pacing, RateScalesTheSchedule) {
    auto src = make({.rate = 4.0, .fast = false, .device = "", .max_records_per_wake = 64});
    src.start(mono_from_ns(kStart));
    src.on_wake(mono_from_ns(kStart));
    EXPECT_EQ(src.wake_at(), mono_from_ns(kStart + kS / 4));
    src.on_wake(mono_from_ns(kStart + kS / 4));
    EXPECT_EQ(src.wake_at(), mono_from_ns(kStart + kS / 2));
    src.on_wake(mono_from_ns(kStart + 5 * kS / 8));  // 2.5 s recorded = 0.625 s real
    EXPECT_TRUE(src.finished());
}

TEST_F(Pacing, FastModeIsBoundedPerWakeAndIgnoresTheClock) {
    auto src = make({.rate = 1.0, .fast = true, .device = "", .max_records_per_wake = 2});
    src.start(mono_from_ns(kStart));
    ASSERT_TRUE(src.wake_at().has_value());
    EXPECT_LE(*src.wake_at(), mono_from_ns(kStart));  // due at once
    src.on_wake(mono_from_ns(kStart));
    EXPECT_EQ(emitted(src), 2u);
    EXPECT_LE(*src.wake_at(), mono_from_ns(kStart));
    src.on_wake(mono_from_ns(kStart));
    EXPECT_EQ(emitted(src), 4u);
    EXPECT_FALSE(src.finished());
    src.on_wake(mono_from_ns(kStart));
    EXPECT_EQ(emitted(src), 5u);
    EXPECT_TRUE(src.finished());
    std::size_t finished_events = 0;
    for (auto k : sink_.event_kinds()) finished_events += k == hal::SourceEvent::Kind::Finished;
    src.on_wake(mono_from_ns(kStart));
    EXPECT_EQ(finished_events, 1u);
    EXPECT_EQ(sink_.event_kinds().size(), 2u);  // Opened, Finished: nothing after the end
}

TEST_F(Pacing, PausedEmitsNothingUntilResumed) {
    auto src = make({.rate = 1.0, .fast = true, .device = "", .max_records_per_wake = 64});
    src.start(mono_from_ns(kStart));
    src.set_paused(true);
    EXPECT_FALSE(src.wake_at().has_value());
    src.on_wake(mono_from_ns(kStart));
    EXPECT_EQ(emitted(src), 0u);
    src.set_paused(false);
    ASSERT_TRUE(src.wake_at().has_value());
    src.on_wake(mono_from_ns(kStart));
    EXPECT_EQ(emitted(src), 5u);
    EXPECT_TRUE(src.finished());
}

}  // namespace
}  // namespace seampos
