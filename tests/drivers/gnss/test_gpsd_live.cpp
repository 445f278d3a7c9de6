// GpsdSource against a real gpsd (Debian's /usr/sbin/gpsd) reading a real
// pseudo-terminal fed with a receiver log from gpsd's regression suite; gpsd is
// then killed and restarted to check Lost, Recovered and that fixes resume.
#include <gtest/gtest.h>

#include <poll.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "drivers/gnss/gpsd_source.hpp"
#include "support/gpsd_pty.hpp"
#include "support/shared_data.hpp"

namespace seampos {
namespace {

using namespace std::chrono_literals;
using drivers::gnss::GpsdOptions;
using drivers::gnss::GpsdSource;
using Kind = hal::SourceEvent::Kind;

hal::MonoTime mono_now() {
    timespec ts{};
    ::clock_gettime(CLOCK_MONOTONIC, &ts);
    return hal::mono_from_ns(ts.tv_sec * hal::kNsPerSecond + ts.tv_nsec);
}

struct Collect final : hal::MeasurementSink {
    std::vector<hal::GnssFix> fixes;
    std::vector<hal::GnssSky> skies;
    std::vector<hal::SourceEvent> events;
    void on_measurement(const hal::Measurement& m) override {
        if (auto* f = std::get_if<hal::GnssFix>(&m)) fixes.push_back(*f);
        if (auto* s = std::get_if<hal::GnssSky>(&m)) skies.push_back(*s);
        if (auto* e = std::get_if<hal::SourceEvent>(&m)) events.push_back(*e);
    }
    std::size_t positioned() const {
        return static_cast<std::size_t>(std::count_if(
            fixes.begin(), fixes.end(), [](const hal::GnssFix& f) { return f.lat_deg && f.lon_deg; }));
    }
    bool has(Kind k) const {
        return std::any_of(events.begin(), events.end(), [k](const auto& e) { return e.kind == k; });
    }
};

struct Tap final : hal::RawTap {
    std::vector<std::string> nmea;
    void on_raw(std::string_view, std::string_view stream, hal::MonoTime, std::span<const char> b) override {
        if (stream == "gnss.nmea") nmea.emplace_back(b.data(), b.size());
    }
};

// Drives the source like the daemon's loop, feeding one log line to the pty
// every kPace, until done() or the deadline.
class Driver {
public:
    Driver(GpsdSource& src, int master, const std::vector<std::string>& lines)
        : src_(src), master_(master), lines_(lines) {}

    bool run(const std::function<bool()>& done, hal::Duration limit, bool feed) {
        const auto deadline = mono_now() + limit;
        while (!done()) {
            const auto now = mono_now();
            if (now >= deadline) return false;
            if (feed && now >= next_write_) write_next(now);
            auto until = deadline;
            if (feed) until = std::min(until, next_write_);
            if (auto w = src_.wake_at()) until = std::min(until, *w);
            const auto ms = std::max<std::int64_t>(0, (until - now).count() / 1'000'000);
            pollfd p{src_.fd(), POLLIN, 0};
            const int n = ::poll(&p, src_.fd() >= 0 ? 1 : 0, static_cast<int>(ms));
            const auto t = mono_now();
            if (n > 0 && (p.revents & (POLLIN | POLLHUP | POLLERR)) != 0) src_.on_readable(t);
            if (auto w = src_.wake_at(); w && t >= *w) src_.on_wake(t);
        }
        return true;
    }
    void rewind() { next_line_ = 0; }

private:
    static constexpr hal::Duration kPace = 25ms;
    void write_next(hal::MonoTime now) {
        next_write_ = now + kPace;
        if (next_line_ >= lines_.size()) return;
        const std::string& l = lines_[next_line_++];
        ASSERT_EQ(::write(master_, l.data(), l.size()), static_cast<ssize_t>(l.size()));
    }

    GpsdSource& src_;
    int master_;
    const std::vector<std::string>& lines_;
    std::size_t next_line_ = 0;
    hal::MonoTime next_write_{};
};

void expect_mt3339_position(const Collect& c) {
    std::size_t checked = 0;
    for (const auto& f : c.fixes) {
        if (!f.lat_deg || !f.lon_deg) continue;
        EXPECT_NEAR(*f.lat_deg, 44.0688, 1e-3);
        EXPECT_NEAR(*f.lon_deg, -121.3142, 1e-3);
        EXPECT_EQ(f.device, "gnss0");
        ++checked;
    }
    EXPECT_GT(checked, 0U);
}

TEST(GpsdLive, FixesThroughRealGpsdSurviveItsRestart) {
    SEAMPOS_REQUIRE_SHARED(log, "data/gpsd-regress/mt3339.log");
    if (!std::filesystem::exists(test::kGpsdPath)) {
        if (test::running_in_ci()) {
            FAIL() << test::kGpsdPath << " missing (scripts/install-deps.sh installs gpsd)";
        }
        GTEST_SKIP() << test::kGpsdPath << " not installed";
    }
    const auto lines = test::receiver_lines(log);
    ASSERT_GT(lines.size(), 100U);
    test::GpsdOnPty gpsd;
    ASSERT_TRUE(gpsd.ready());
    ASSERT_TRUE(gpsd.start()) << "gpsd did not listen on port " << gpsd.port();

    Collect sink;
    Tap tap;
    GpsdOptions o;
    o.host = "127.0.0.1";
    o.port = std::to_string(gpsd.port());
    o.backoff.min = 100ms;
    o.backoff.max = 400ms;
    GpsdSource src(o, sink, &tap);
    Driver drive(src, gpsd.master(), lines);

    // 1. Connected, and fixes carry the log's position.
    ASSERT_TRUE(drive.run([&] { return sink.positioned() >= 5; }, 12s, true))
        << "fixes " << sink.fixes.size() << ", positioned " << sink.positioned();
    ASSERT_FALSE(sink.events.empty());
    EXPECT_EQ(sink.events.front().kind, Kind::Opened);
    expect_mt3339_position(sink);
    // gpsd reports 2D until the epoch's GSA says 3D; the log's fixes are 3D from
    // then on. Its first 3D reports can come before an RMC has dated an epoch or
    // a GGA has given its altitude (gpsfake shows the same; on a loaded machine
    // gpsd reports a partial epoch more often), so the first complete one is checked.
    const auto it = std::find_if(sink.fixes.begin(), sink.fixes.end(), [](const auto& f) {
        return f.mode == hal::FixMode::Fix3D && f.t_utc.has_value() && f.alt_msl_m.has_value();
    });
    ASSERT_NE(it, sink.fixes.end()) << "no dated 3D fix with an altitude";
    const hal::GnssFix& first = *it;
    EXPECT_EQ(first.quality, hal::GnssQuality::Differential);
    ASSERT_TRUE(first.alt_msl_m);
    EXPECT_NEAR(*first.alt_msl_m, 1127.7, 0.05);
    ASSERT_TRUE(first.t_utc);
    // The log's epochs are 2015-04-13T20:26:40Z and the ~35 s after. gpsd 3.22
    // takes an NMEA date older than its build-time pivot for a GPS week rollover
    // and moves it 1024 weeks on (to 2034-11-28); either is the log's time of day.
    constexpr std::int64_t kRollover_s = 1024LL * 7 * 86400;
    std::int64_t since_s = hal::to_ns(*first.t_utc) / hal::kNsPerSecond - 1428956800LL;
    if (since_s >= kRollover_s) since_s -= kRollover_s;
    EXPECT_GE(since_s, 0);
    EXPECT_LT(since_s, 100);
    EXPECT_FALSE(tap.nmea.empty()) << "the tap gets gpsd's NMEA for the recorder";
    if (!tap.nmea.empty()) {
        EXPECT_EQ(tap.nmea.front().front(), '$');
    }

    // 2. gpsd goes away: Lost.
    gpsd.stop();
    ASSERT_TRUE(drive.run([&] { return sink.has(Kind::Lost); }, 5s, false));
    EXPECT_EQ(src.fd(), -1);
    EXPECT_TRUE(src.wake_at()) << "a reconnect is scheduled";

    // 3. gpsd is back: Recovered, and fixes resume.
    ASSERT_TRUE(gpsd.start());
    ASSERT_TRUE(drive.run([&] { return sink.has(Kind::Recovered); }, 5s, false));
    const std::size_t before = sink.positioned();
    drive.rewind();
    ASSERT_TRUE(drive.run([&] { return sink.positioned() >= before + 5; }, 12s, true))
        << "fixes after restart: " << sink.positioned() - before;
    expect_mt3339_position(sink);
    EXPECT_FALSE(sink.skies.empty()) << "the log's GSV cycles come back as SKY";
    for (const auto& c : src.counters()) {
        if (c.name == "connects") {
            EXPECT_EQ(c.value, 2U);
        }
        if (c.name == "losses") {
            EXPECT_EQ(c.value, 1U);
        }
    }
}

TEST(GpsdSourceFailure, NoGpsdListeningIsLostOnceThenRetried) {
    const int port = test::free_tcp_port();
    ASSERT_GT(port, 0);
    Collect sink;
    GpsdOptions o;
    o.host = "127.0.0.1";
    o.port = std::to_string(port);
    o.backoff.min = 50ms;
    o.backoff.max = 100ms;
    GpsdSource src(o, sink, nullptr);
    hal::MonoTime now = mono_now();
    src.on_wake(now);
    ASSERT_TRUE(src.wake_at());
    EXPECT_EQ(*src.wake_at() - now, 50ms);
    now = *src.wake_at();
    src.on_wake(now);
    EXPECT_EQ(*src.wake_at() - now, 100ms);
    ASSERT_EQ(sink.events.size(), 1U);
    EXPECT_EQ(sink.events[0].kind, Kind::Lost);
    EXPECT_NE(sink.events[0].detail.find("127.0.0.1:" + o.port), std::string::npos) << sink.events[0].detail;
    EXPECT_EQ(src.fd(), -1);
}

TEST(GpsdSourceFactory, ValidatesOptions) {
    Collect sink;
    drivers::DriverSpec spec{"gpsd", "gnss1", {{"port", "70000"}}};
    try {
        (void)drivers::make_source(spec, sink, nullptr);
        FAIL();
    } catch (const drivers::DriverOptionError& e) {
        EXPECT_EQ(e.key, "port");
    }
    spec.options = {{"ep_errors", "yes"}};
    EXPECT_THROW((void)drivers::make_source(spec, sink, nullptr), drivers::DriverOptionError);
    spec.options = {{"path", "/dev/ttyACM0"}};
    EXPECT_THROW((void)drivers::make_source(spec, sink, nullptr), drivers::DriverOptionError);
    spec.options = {{"host", "localhost"}, {"port", "2947"}, {"ep_errors", "true"}};
    EXPECT_EQ(drivers::make_source(spec, sink, nullptr)->name(), "gpsd:gnss1");
    EXPECT_EQ(drivers::gnss::kGpsdOptionKeys.size(), 3U);
}

}  // namespace
}  // namespace seampos
