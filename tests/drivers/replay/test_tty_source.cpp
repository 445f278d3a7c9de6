// TtySource over a real pseudo-terminal pair. The device path is a symlink that the
// test re-points at a new pty, because a pty's slave node disappears with its master.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <poll.h>
#include <stdlib.h>
#include <time.h>
#include <unistd.h>

#include "drivers/gnss/tty_source.hpp"
#include "support.hpp"

namespace seampos {
namespace {

using drivers::gnss::TtyOptions;
using drivers::gnss::TtySource;
using Kind = hal::SourceEvent::Kind;

hal::MonoTime mono_now() {
    timespec ts{};
    ::clock_gettime(CLOCK_MONOTONIC, &ts);
    return hal::mono_from_ns(ts.tv_sec * hal::kNsPerSecond + ts.tv_nsec);
}

struct Pty {
    int master = -1;
    std::string slave;
};

Pty open_pty() {
    Pty p;
    p.master = ::posix_openpt(O_RDWR | O_NOCTTY);
    if (p.master < 0 || ::grantpt(p.master) != 0 || ::unlockpt(p.master) != 0) return {};
    char name[128];
    if (::ptsname_r(p.master, name, sizeof name) != 0) return {};
    p.slave = name;
    return p;
}

void point_link(const std::filesystem::path& link, const std::string& target) {
    const auto tmp = link.string() + ".new";
    std::filesystem::remove(tmp);
    std::filesystem::create_symlink(target, tmp);
    std::filesystem::rename(tmp, link);  // atomic: the source never sees a missing link mid-swap
}

struct Tap final : hal::RawTap {
    std::vector<std::string> lines;
    void on_raw(std::string_view, std::string_view stream, hal::MonoTime, std::span<const char> b) override {
        if (stream == "gnss.nmea") lines.emplace_back(b.data(), b.size());
    }
};

std::string epoch(int second) {
    // Real receiver output (gpsd's mt3339.log), two sentences per epoch.
    static const char* const kLines[][2] = {
        {"$GPGGA,202640.000,4404.1306,N,12118.8515,W,2,10,0.98,1127.7,M,-19.6,M,0000,0000*6C",
         "$GPRMC,202640.000,A,4404.1306,N,12118.8515,W,0.03,225.97,130415,,,D*73"},
        {"$GPGGA,202641.000,4404.1305,N,12118.8515,W,2,11,0.83,1127.7,M,-19.6,M,0000,0000*65",
         "$GPRMC,202641.000,A,4404.1305,N,12118.8515,W,0.01,201.71,130415,,,D*7D"},
        {"$GPGGA,202642.000,4404.1305,N,12118.8515,W,2,11,0.83,1127.7,M,-19.6,M,0000,0000*66",
         "$GPRMC,202642.000,A,4404.1305,N,12118.8515,W,0.00,0.00,130415,,,D*7A"},
    };
    return std::string(kLines[second][0]) + "\r\n" + kLines[second][1] + "\r\n";
}

void write_all(int fd, const std::string& s) {
    ASSERT_EQ(::write(fd, s.data(), s.size()), static_cast<ssize_t>(s.size()));
}

// Polls the source's fd like the daemon's loop until `done` or a 3 s timeout.
template <class Done>
bool pump(TtySource& src, Done done) {
    const auto deadline = mono_now() + std::chrono::seconds(3);
    while (!done() && mono_now() < deadline) {
        if (src.fd() < 0) return done();
        pollfd p{src.fd(), POLLIN, 0};
        if (::poll(&p, 1, 50) > 0) src.on_readable(mono_now());
    }
    return done();
}

TEST(TtySource, ReadsAPtyLosesItOnHangupAndRecovers) {
    test::TempDir dir;
    const auto link = dir / "gnss";
    Pty first = open_pty();
    ASSERT_GE(first.master, 0) << "posix_openpt failed";
    point_link(link, first.slave);

    test::CollectingSink sink;
    Tap tap;
    TtyOptions o;
    o.path = link.string();
    o.baud = 115200;
    o.device = "gnss0";
    o.backoff.min = std::chrono::milliseconds(10);
    o.backoff.max = std::chrono::milliseconds(40);
    TtySource src(o, sink, &tap);
    EXPECT_EQ(src.fd(), -1);  // no I/O until the loop wakes it
    ASSERT_TRUE(src.wake_at().has_value());
    src.on_wake(mono_now());
    ASSERT_GE(src.fd(), 0);
    ASSERT_EQ(sink.event_kinds(), std::vector<Kind>{Kind::Opened});

    write_all(first.master, epoch(0) + epoch(1));
    ASSERT_TRUE(pump(src, [&] { return tap.lines.size() >= 4; }));
    EXPECT_EQ(tap.lines[0], epoch(0).substr(0, epoch(0).find('\r')));  // framed, CR/LF stripped
    // Silence: the epoch still open is emitted at the 1.5 s deadline.
    ASSERT_TRUE(src.wake_at().has_value());
    src.on_wake(*src.wake_at());
    EXPECT_EQ(test::counter(src.counters(), "silence_flushes"), 1u);
    const auto fixes = sink.of<hal::GnssFix>();
    ASSERT_EQ(fixes.size(), 2u);
    EXPECT_EQ(fixes[0].device, "gnss0");
    EXPECT_NEAR(fixes[1].lat_deg.value_or(0), 44.0 + 4.1305 / 60.0, 1e-6);

    // Hang-up: the master goes away.
    ::close(first.master);
    ASSERT_TRUE(pump(src, [&] { return src.fd() < 0; }));
    ASSERT_EQ(sink.event_kinds().back(), Kind::Lost);
    EXPECT_EQ(test::counter(src.counters(), "losses"), 1u);

    // The link is dangling: retries fail quietly, backing off.
    const auto first_retry = src.wake_at().value();
    src.on_wake(first_retry);
    EXPECT_EQ(src.fd(), -1);
    EXPECT_EQ(test::counter(src.counters(), "open_failures"), 1u);
    const auto second_retry = src.wake_at().value();
    EXPECT_EQ(second_retry - first_retry, std::chrono::milliseconds(20));
    EXPECT_EQ(sink.event_kinds().size(), 2u);  // still Opened, Lost: one Lost per outage

    Pty second = open_pty();
    ASSERT_GE(second.master, 0);
    point_link(link, second.slave);
    src.on_wake(second_retry);
    ASSERT_GE(src.fd(), 0);
    EXPECT_EQ(sink.event_kinds().back(), Kind::Recovered);
    write_all(second.master, epoch(2));
    ASSERT_TRUE(pump(src, [&] { return tap.lines.size() >= 6; }));
    src.on_wake(*src.wake_at());
    EXPECT_EQ(sink.of<hal::GnssFix>().size(), 3u);
    EXPECT_EQ(test::counter(src.counters(), "opens"), 2u);
    ::close(second.master);
}

TEST(TtySource, AMissingDeviceIsLostOnceThenRecovered) {
    test::TempDir dir;
    const auto link = dir / "gnss";
    test::CollectingSink sink;
    TtyOptions o;
    o.path = link.string();
    o.backoff.min = std::chrono::milliseconds(100);
    o.backoff.max = std::chrono::milliseconds(250);
    TtySource src(o, sink, nullptr);
    auto t = mono_now();
    src.on_wake(t);
    ASSERT_EQ(sink.event_kinds(), std::vector<Kind>{Kind::Lost});
    EXPECT_NE(sink.of<hal::SourceEvent>()[0].detail.find("No such file"), std::string::npos);
    std::vector<std::int64_t> gaps_ms;
    for (int i = 0; i < 4; ++i) {
        const auto next = src.wake_at().value();
        gaps_ms.push_back(std::chrono::duration_cast<std::chrono::milliseconds>(next - t).count());
        t = next;
        src.on_wake(t);
    }
    EXPECT_EQ(gaps_ms, (std::vector<std::int64_t>{100, 200, 250, 250}));  // doubling, capped
    Pty pty = open_pty();
    ASSERT_GE(pty.master, 0);
    point_link(link, pty.slave);
    src.on_wake(src.wake_at().value());
    EXPECT_EQ(sink.event_kinds(), (std::vector<Kind>{Kind::Lost, Kind::Recovered}));
    ::close(pty.master);
}

TEST(TtySource, RejectsBadOptions) {
    test::CollectingSink sink;
    TtyOptions o;
    o.path = "/dev/null";
    o.baud = 1234;
    EXPECT_THROW(TtySource(o, sink, nullptr), std::invalid_argument);
    o.baud = 921600;
    o.path.clear();
    EXPECT_THROW(TtySource(o, sink, nullptr), std::invalid_argument);
    for (int b : drivers::gnss::supported_bauds()) EXPECT_TRUE(drivers::gnss::is_supported_baud(b));
}

}  // namespace
}  // namespace seampos
