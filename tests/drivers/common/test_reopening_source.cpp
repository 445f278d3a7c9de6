// The reopening skeleton every device source shares, on a scripted device:
// which events reach the sink, when the next attempt is due, and that a failed
// or lost device is closed. Also the fd owner and the byte-order readers.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <array>
#include <chrono>
#include <cstdint>
#include <deque>
#include <string>
#include <variant>
#include <vector>

#include "drivers/common/le_bytes.hpp"
#include "drivers/common/reopening_source.hpp"
#include "drivers/common/unique_fd.hpp"

namespace seampos {
namespace {

using drivers::BackoffOptions;
using Kind = hal::SourceEvent::Kind;
using namespace std::chrono_literals;

struct EventLog final : hal::MeasurementSink {
    std::vector<hal::SourceEvent> events;
    void on_measurement(const hal::Measurement& m) override {
        if (const auto* e = std::get_if<hal::SourceEvent>(&m)) events.push_back(*e);
    }
};

// A device whose open attempts succeed or fail as scripted.
class ScriptedSource final : public drivers::ReopeningSource {
public:
    ScriptedSource(std::deque<bool> opens, hal::MeasurementSink& sink)
        : ReopeningSource(BackoffOptions{100ms, 400ms}, sink), opens_(std::move(opens)) {}
    std::string name() const override { return "scripted:dev0"; }
    int fd() const override { return -1; }
    void on_readable(hal::MonoTime) override {}
    hal::Counters counters() const override { return {{"opens", reconnect().successes(), "opened"}}; }
    bool is_open() const override { return open_; }
    void go_away(hal::MonoTime now) { lose(now, "gone"); }

    int closes = 0;
    int opened_hooks = 0;
    int open_wakes = 0;

private:
    OpenResult open_device(hal::MonoTime) override {
        const bool ok = !opens_.empty() && opens_.front();
        if (!opens_.empty()) opens_.pop_front();
        if (!ok) return OpenResult::failed("refused " + std::to_string(++attempts_));
        open_ = true;
        return OpenResult::ok("/dev/scripted");
    }
    void close_device() override {
        ++closes;
        open_ = false;
    }
    void on_opened(hal::MonoTime) override { ++opened_hooks; }
    std::optional<hal::MonoTime> open_wake_at() const override { return hal::mono_from_ns(42); }
    void on_open_wake(hal::MonoTime) override { ++open_wakes; }

    std::deque<bool> opens_;
    bool open_ = false;
    int attempts_ = 0;
};

hal::MonoTime at_ms(std::int64_t ms) { return hal::mono_from_ns(ms * 1'000'000); }

TEST(ReopeningSource, FailuresReportLostOnceAndBackOff) {
    EventLog log;
    ScriptedSource src({false, false, true}, log);
    ASSERT_EQ(src.wake_at(), hal::MonoTime{});  // the first attempt is due at once
    src.on_wake(at_ms(0));
    EXPECT_EQ(src.wake_at(), at_ms(100));
    src.on_wake(at_ms(50));  // not due yet: no attempt
    EXPECT_EQ(src.closes, 1);
    src.on_wake(at_ms(100));
    EXPECT_EQ(src.wake_at(), at_ms(300));  // doubled
    EXPECT_EQ(src.closes, 2);              // every failed attempt is closed
    src.on_wake(at_ms(300));
    ASSERT_EQ(log.events.size(), 2u);
    EXPECT_EQ(log.events[0].kind, Kind::Lost);
    EXPECT_EQ(log.events[0].detail, "refused 1");
    EXPECT_EQ(log.events[0].source, "scripted:dev0");
    EXPECT_EQ(log.events[1].kind, Kind::Recovered);  // after an outage, not Opened
    EXPECT_EQ(log.events[1].detail, "/dev/scripted");
    EXPECT_EQ(src.opened_hooks, 1);
}

TEST(ReopeningSource, OpenDeviceWakesThroughTheDriver) {
    EventLog log;
    ScriptedSource src({true}, log);
    src.on_wake(at_ms(0));
    ASSERT_EQ(log.events.size(), 1u);
    EXPECT_EQ(log.events[0].kind, Kind::Opened);
    EXPECT_EQ(src.wake_at(), hal::mono_from_ns(42));
    EXPECT_EQ(src.open_wakes, 0);  // the open itself is not an open wake-up
    src.on_wake(at_ms(1));
    EXPECT_EQ(src.open_wakes, 1);
}

TEST(ReopeningSource, LostDeviceIsClosedAndRetriedAfterMinBackoff) {
    EventLog log;
    ScriptedSource src({true, true}, log);
    src.on_wake(at_ms(0));
    src.go_away(at_ms(1000));
    EXPECT_FALSE(src.is_open());
    EXPECT_EQ(src.closes, 1);
    EXPECT_EQ(src.wake_at(), at_ms(1100));
    src.on_wake(at_ms(1100));
    ASSERT_EQ(log.events.size(), 3u);
    EXPECT_EQ(log.events[1].kind, Kind::Lost);
    EXPECT_EQ(log.events[1].detail, "gone");
    EXPECT_EQ(log.events[2].kind, Kind::Recovered);
    EXPECT_EQ(src.counters().front().value, 2u);
}

TEST(UniqueFd, ClosesOnDestructionAndMovesOwnership) {
    std::array<int, 2> p{};
    ASSERT_EQ(::pipe(p.data()), 0);
    const int read_end = p[0];
    {
        drivers::UniqueFd a(read_end);
        drivers::UniqueFd b(std::move(a));
        EXPECT_FALSE(a);
        EXPECT_EQ(b.get(), read_end);
        EXPECT_NE(::fcntl(read_end, F_GETFD), -1);
    }
    EXPECT_EQ(::fcntl(read_end, F_GETFD), -1);  // closed with its last owner
    drivers::UniqueFd w(p[1]);
    EXPECT_EQ(w.release(), p[1]);
    EXPECT_NE(::fcntl(p[1], F_GETFD), -1);  // released, not closed
    ::close(p[1]);
}

TEST(ByteOrder, LittleAndBigEndianReadsAssembleTheSameBytesOppositeWays) {
    const std::array<std::uint8_t, 9> b{0x00, 0x01, 0x02, 0x03, 0x04, 0x05, 0x06, 0x07, 0x08};
    EXPECT_EQ(drivers::le16(b, 1), 0x0201);
    EXPECT_EQ(drivers::be16(b, 1), 0x0102);
    EXPECT_EQ(drivers::le32(b, 1), 0x04030201u);
    EXPECT_EQ(drivers::le64(b, 1), 0x0807060504030201ull);
    EXPECT_EQ(drivers::be_bytes(b, 1, 3), 0x010203u);
    EXPECT_EQ(drivers::le_bytes(b, 1, 3), 0x030201u);
}

}  // namespace
}  // namespace seampos
