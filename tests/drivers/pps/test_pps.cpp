// PPS pure parts (pps.csv rows, timespec conversion, REALTIME->MONOTONIC mapping,
// sequence tracking, GPIO stamp clock detection) and the open-failure paths of
// the kernel and GPIO PPS sources on this machine's real (absent) devices.
#include <gtest/gtest.h>

#include <time.h>

#include <filesystem>
#include <fstream>
#include <limits>
#include <vector>

#include "drivers/pps/gpio_pps.hpp"
#include "drivers/pps/kernel_pps.hpp"
#include "drivers/pps/pps_csv.hpp"

namespace seampos {
namespace {

using namespace drivers::pps;
using Kind = hal::SourceEvent::Kind;

struct Collect final : hal::MeasurementSink {
    std::vector<hal::Measurement> all;
    void on_measurement(const hal::Measurement& m) override { all.push_back(m); }
    std::vector<hal::SourceEvent> events() const {
        std::vector<hal::SourceEvent> out;
        for (const auto& m : all) {
            if (auto* e = std::get_if<hal::SourceEvent>(&m)) out.push_back(*e);
        }
        return out;
    }
};

TEST(PpsCsv, RoundTrip) {
    const hal::PpsEdge e{"pps0", hal::mono_from_ns(12345678901234), 42};
    const std::string row = format_pps_row(e);
    EXPECT_EQ(row, "12345678901234,42");
    const auto back = parse_pps_row(row, "pps0");
    ASSERT_TRUE(back);
    EXPECT_EQ(back->t_assert, e.t_assert);
    EXPECT_EQ(back->sequence, 42U);
    EXPECT_EQ(back->device, "pps0");
    const hal::PpsEdge extreme{"d", hal::mono_from_ns(std::numeric_limits<std::int64_t>::min()),
                               std::numeric_limits<std::uint64_t>::max()};
    const auto x = parse_pps_row(format_pps_row(extreme), "d");
    ASSERT_TRUE(x);
    EXPECT_EQ(x->t_assert, extreme.t_assert);
    EXPECT_EQ(x->sequence, extreme.sequence);
}

TEST(PpsCsv, RejectsWhatIsNotARow) {
    EXPECT_TRUE(parse_pps_row("5,1\r", "d"));
    for (const char* bad : {"", "t_assert_ns,sequence", "5", "5,", ",1", "5,1,2", "5,-1", "x,1",
                            "5 ,1", "5,1 ", "99999999999999999999,1", "+5,1", "5,1\n"}) {
        EXPECT_FALSE(parse_pps_row(bad, "d")) << '"' << bad << '"';
    }
    EXPECT_EQ(kPpsCsvHeader, "t_assert_ns,sequence");
}

TEST(PpsTime, TimespecToNs) {
    EXPECT_EQ(timespec_to_ns({1, 999'999'999}), 1'999'999'999);
    EXPECT_EQ(timespec_to_ns({0, 0}), 0);
    EXPECT_EQ(timespec_to_ns({-2, 500'000'000}), -1'500'000'000);
    EXPECT_FALSE(timespec_to_ns({1, 1'000'000'000}));
    EXPECT_FALSE(timespec_to_ns({1, -1}));
    EXPECT_FALSE(timespec_to_ns({std::numeric_limits<time_t>::max(), 0}));
}

TEST(PpsTime, RealtimeMapsToMonotonicThroughTheSampledOffset) {
    // Monotonic 100 s into boot, realtime 2024-03-15: offset realtime - mono.
    const ClockSample s{100'000'000'000, 1'710'496'800'000'000'500, 100'000'001'000};
    EXPECT_EQ(realtime_minus_mono_ns(s), 1'710'496'800'000'000'500 - 100'000'000'500);
    // An edge 0.3 s before the realtime reading is 0.3 s before the mono midpoint.
    const std::int64_t edge_real = s.realtime_ns - 300'000'000;
    EXPECT_EQ(realtime_to_mono_ns(edge_real, s), 100'000'000'500 - 300'000'000);
}

TEST(PpsTime, TightestSampleWins) {
    const std::vector<ClockSample> samples{{0, 1000, 90}, {200, 1300, 210}, {300, 1000, 250}, {400, 1500, 440}};
    const auto best = tightest_sample(samples);
    ASSERT_TRUE(best);
    EXPECT_EQ(best->mono_before_ns, 200);  // spread 10; the negative spread one is skipped
    EXPECT_FALSE(tightest_sample(std::vector<ClockSample>{{10, 0, 5}}));
}

TEST(PpsTime, MappingAgreesWithTheLiveClocks) {
    // Stamp "now" on CLOCK_REALTIME and map it: it must land within the sampling
    // spread of CLOCK_MONOTONIC read at the same moment.
    timespec a{}, r{}, b{}, m{};
    ::clock_gettime(CLOCK_MONOTONIC, &a);
    ::clock_gettime(CLOCK_REALTIME, &r);
    ::clock_gettime(CLOCK_MONOTONIC, &b);
    const ClockSample s{*timespec_to_ns(a), *timespec_to_ns(r), *timespec_to_ns(b)};
    timespec edge{};
    ::clock_gettime(CLOCK_REALTIME, &edge);
    ::clock_gettime(CLOCK_MONOTONIC, &m);
    const std::int64_t mapped = realtime_to_mono_ns(*timespec_to_ns(edge), s);
    EXPECT_LE(std::abs(mapped - *timespec_to_ns(m)), 5'000'000) << "within 5 ms";
    EXPECT_TRUE(plausible_edge(mapped, *timespec_to_ns(m)));
}

TEST(PpsTime, PlausibleEdgeWindow) {
    const std::int64_t now = 50 * hal::kNsPerSecond;
    EXPECT_TRUE(plausible_edge(now, now));
    EXPECT_TRUE(plausible_edge(now - 1'999'000'000, now));
    EXPECT_FALSE(plausible_edge(now - 2'000'000'001, now));
    EXPECT_TRUE(plausible_edge(now + 1'000'000, now));
    EXPECT_FALSE(plausible_edge(now + 1'000'001, now));
}

TEST(PpsTime, GpioStampsOnEitherClock) {
    const ClockSample s{100'000'000'000, 1'710'496'800'000'000'000, 100'000'000'000};
    // Kernel >= 5.7: a monotonic stamp passes unchanged.
    EXPECT_EQ(event_time_to_mono(99'900'000'000, s), 99'900'000'000);
    // Older kernel: a realtime stamp 0.1 s ago is converted.
    EXPECT_EQ(event_time_to_mono(1'710'496'799'900'000'000, s), 99'900'000'000);
    // Neither: an hour-old monotonic stamp.
    EXPECT_FALSE(event_time_to_mono(100'000'000'000 - 3600 * hal::kNsPerSecond, s));
}

TEST(PpsSequence, CountsGapsRepeatsAndRestarts) {
    SequenceTracker t;
    using S = SequenceTracker::Step;
    EXPECT_EQ(t.observe(10), S::First);
    EXPECT_EQ(t.observe(10), S::Repeat);
    EXPECT_EQ(t.observe(11), S::Next);
    EXPECT_EQ(t.observe(15), S::Gap);
    EXPECT_EQ(t.missed(), 3U);
    EXPECT_EQ(t.observe(2), S::Restart);
    EXPECT_EQ(t.restarts(), 1U);
    EXPECT_EQ(t.observe(3), S::Next);
    EXPECT_EQ(t.observe(5), S::Gap);
    EXPECT_EQ(t.missed(), 4U);
    t.reset();
    EXPECT_EQ(t.observe(100), S::First);
    EXPECT_EQ(t.missed(), 4U);
}

// ---- the devices: this machine has no /dev/pps* and no GPIO chip ----

TEST(KernelPpsSource, MissingDeviceIsReportedOnceAndRetriedWithBackoff) {
    Collect sink;
    KernelPpsOptions o;
    o.path = "/dev/pps-seampos-absent";
    o.backoff.min = std::chrono::milliseconds(100);
    o.backoff.max = std::chrono::milliseconds(400);
    KernelPpsSource src(o, sink, nullptr);
    EXPECT_EQ(src.fd(), -1);
    ASSERT_TRUE(src.wake_at());
    hal::MonoTime now = hal::mono_from_ns(1'000'000'000);
    std::vector<std::int64_t> gaps;
    for (int i = 0; i < 5; ++i) {
        src.on_wake(now);
        ASSERT_TRUE(src.wake_at());
        gaps.push_back((*src.wake_at() - now).count());
        now = *src.wake_at();
    }
    EXPECT_EQ(gaps, (std::vector<std::int64_t>{100'000'000, 200'000'000, 400'000'000, 400'000'000,
                                               400'000'000}));
    const auto events = sink.events();
    ASSERT_EQ(events.size(), 1U) << "Lost once per outage, not per retry";
    EXPECT_EQ(events[0].kind, Kind::Lost);
    EXPECT_NE(events[0].detail.find("/dev/pps-seampos-absent"), std::string::npos) << events[0].detail;
    EXPECT_NE(events[0].detail.find("No such file"), std::string::npos) << events[0].detail;
    // An early wake-up does nothing.
    src.on_wake(now - std::chrono::milliseconds(1));
    for (const auto& c : src.counters()) {
        if (c.name == "open_failures") {
            EXPECT_EQ(c.value, 5U);
        }
    }
}

TEST(KernelPpsSource, ANonPpsDeviceIsRejectedClearly) {
    Collect sink;
    KernelPpsOptions o;
    o.path = "/dev/null";
    KernelPpsSource src(o, sink, nullptr);
    src.on_wake(hal::mono_from_ns(0));
    const auto events = sink.events();
    ASSERT_EQ(events.size(), 1U);
    EXPECT_EQ(events[0].kind, Kind::Lost);
    EXPECT_NE(events[0].detail.find("/dev/null: not a PPS device"), std::string::npos) << events[0].detail;
}

TEST(KernelPpsSource, FactoryValidatesOptions) {
    Collect sink;
    drivers::DriverSpec spec{"pps-kernel", "pps1", {}};
    try {
        (void)drivers::make_source(spec, sink, nullptr);
        FAIL() << "path is required";
    } catch (const drivers::DriverOptionError& e) {
        EXPECT_EQ(e.key, "path");
    }
    spec.options = {{"path", "/dev/pps0"}, {"baud", "9600"}};
    try {
        (void)drivers::make_source(spec, sink, nullptr);
        FAIL() << "baud is not a pps-kernel option";
    } catch (const drivers::DriverOptionError& e) {
        EXPECT_EQ(e.key, "baud");
    }
    spec.options = {{"path", "/dev/pps0"}};
    const auto src = drivers::make_source(spec, sink, nullptr);
    EXPECT_EQ(src->name(), "pps-kernel:pps1");
}

TEST(GpioPpsSource, MissingChipIsReportedWithChipAndLine) {
    Collect sink;
    GpioPpsOptions o;
    o.chip = "gpiochip-seampos-absent";
    o.line = 18;
    GpioPpsSource src(o, sink, nullptr);
    EXPECT_EQ(src.fd(), -1);
    const hal::MonoTime t0 = hal::mono_from_ns(0);
    src.on_wake(t0);
    const auto events = sink.events();
    ASSERT_EQ(events.size(), 1U);
    EXPECT_EQ(events[0].kind, Kind::Lost);
    EXPECT_NE(events[0].detail.find("gpio gpiochip-seampos-absent line 18: cannot open chip"),
              std::string::npos)
        << events[0].detail;
    ASSERT_TRUE(src.wake_at());
    EXPECT_EQ(*src.wake_at() - t0, o.backoff.min);
    src.on_wake(*src.wake_at());
    ASSERT_TRUE(src.wake_at());
    EXPECT_EQ(*src.wake_at() - (t0 + o.backoff.min), 2 * o.backoff.min) << "backoff doubles";
    EXPECT_EQ(sink.events().size(), 1U);
}

TEST(GpioPpsSource, FactoryValidatesOptions) {
    Collect sink;
    drivers::DriverSpec spec{"pps-gpio", "pps0", {{"chip", "gpiochip0"}}};
    EXPECT_THROW((void)drivers::make_source(spec, sink, nullptr), drivers::DriverOptionError);
    for (const char* bad : {"", "x", "-1", "18a"}) {
        spec.options["line"] = bad;
        try {
            (void)drivers::make_source(spec, sink, nullptr);
            FAIL() << "line " << bad;
        } catch (const drivers::DriverOptionError& e) {
            EXPECT_EQ(e.key, "line");
        }
    }
    spec.options["line"] = "18";
    EXPECT_EQ(drivers::make_source(spec, sink, nullptr)->name(), "pps-gpio:pps0");
}

}  // namespace
}  // namespace seampos
