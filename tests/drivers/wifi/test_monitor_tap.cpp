// The real kernel capture path: a TAP device with link type
// ARPHRD_IEEE80211_RADIOTAP (803) delivers frames written into its fd to an
// AF_PACKET socket exactly as a monitor interface does. The monitor source runs
// on it in "existing interface, no nl80211" mode: the BPF filter must pass the
// beacons only, with kernel receive times mapped onto CLOCK_MONOTONIC.
// glibc's <net/if.h> first: it tells the kernel's <linux/if.h> not to redefine IFF_*.
#include <net/if.h>
#include <net/if_arp.h>

#include <fcntl.h>
#include <gtest/gtest.h>
#include <linux/if_tun.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <time.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <filesystem>
#include <string>

#include "drivers/registry.hpp"
#include "drivers/wifi/monitor_source.hpp"
#include "nl80211_test_frames.hpp"

namespace wifi = seampos::drivers::wifi;
namespace hal = seampos::hal;

namespace {

std::int64_t mono_ns() {
    timespec ts{};
    ::clock_gettime(CLOCK_MONOTONIC, &ts);
    return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

struct Sink : hal::MeasurementSink {
    std::vector<hal::WifiBeacon> beacons;
    std::vector<hal::SourceEvent> events;
    void on_measurement(const hal::Measurement& m) override {
        if (const auto* b = std::get_if<hal::WifiBeacon>(&m)) beacons.push_back(*b);
        if (const auto* e = std::get_if<hal::SourceEvent>(&m)) events.push_back(*e);
    }
};

struct Tap {
    int fd = -1;
    std::string name;
    std::string error;
    Tap() {
        name = "smtap" + std::to_string(::getpid() % 100000);
        fd = ::open("/dev/net/tun", O_RDWR | O_CLOEXEC);
        if (fd < 0) { error = std::string("open /dev/net/tun: ") + std::strerror(errno); return; }
        ifreq ifr{};
        ifr.ifr_flags = IFF_TAP | IFF_NO_PI;
        std::strncpy(ifr.ifr_name, name.c_str(), IFNAMSIZ - 1);
        if (::ioctl(fd, TUNSETIFF, &ifr) < 0) { error = std::string("TUNSETIFF: ") + std::strerror(errno); return; }
        if (::ioctl(fd, TUNSETLINK, static_cast<unsigned long>(ARPHRD_IEEE80211_RADIOTAP)) < 0) {
            error = std::string("TUNSETLINK 803: ") + std::strerror(errno);
        }
    }
    ~Tap() { if (fd >= 0) ::close(fd); }  // closing a non-persistent tap deletes it
    bool ok() const { return fd >= 0 && error.empty(); }
};

bool ci() { return std::getenv("CI") != nullptr && std::string(std::getenv("CI")) == "true"; }

#define REQUIRE_TAP(tap)                                                                     \
    if (!std::filesystem::exists("/dev/net/tun")) {                                          \
        if (ci()) FAIL() << "/dev/net/tun missing under CI";                                 \
        GTEST_SKIP() << "/dev/net/tun is absent: no TUN/TAP support here";                   \
    }                                                                                        \
    Tap tap;                                                                                 \
    if (!tap.ok()) {                                                                         \
        if (ci()) FAIL() << tap.error;                                                       \
        GTEST_SKIP() << "cannot create a radiotap TAP (" << tap.error << "; needs CAP_NET_ADMIN)"; \
    }

// Reads until `want` beacons arrived or 2 s passed.
void drain(wifi::MonitorSource& src, const Sink& sink, std::size_t want) {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(2);
    while (sink.beacons.size() < want && std::chrono::steady_clock::now() < deadline) {
        pollfd p{src.fd(), POLLIN, 0};
        if (::poll(&p, 1, 50) > 0) src.on_readable(hal::mono_from_ns(mono_ns()));
    }
}

const hal::MacAddress kAp{0x02, 0x11, 0x22, 0x33, 0x44, 0x00};

}  // namespace

TEST(MonitorTap, EmitsExactlyTheBeaconsWithMonotonicReceiveTimes) {
    REQUIRE_TAP(tap);
    Sink sink;
    wifi::MonitorOptions o;
    o.device = "wifi0";
    o.interface = tap.name;
    wifi::MonitorSource src(o, sink, nullptr);
    ASSERT_EQ(src.fd(), -1);
    src.on_wake(hal::mono_from_ns(mono_ns()));
    ASSERT_TRUE(src.is_open()) << (sink.events.empty() ? "" : sink.events.back().detail);
    ASSERT_EQ(sink.events.size(), 1u);
    EXPECT_EQ(sink.events[0].kind, hal::SourceEvent::Kind::Opened);
    EXPECT_FALSE(src.wake_at());  // no hop plan

    const std::int64_t before = mono_ns();
    constexpr int kBeacons = 50;
    for (int i = 0; i < kBeacons; ++i) {
        hal::MacAddress ap = kAp;
        ap[5] = static_cast<std::uint8_t>(i);
        auto b = seampos::test::radiotap_frame(8, ap, 1'000'000ULL * static_cast<unsigned>(i), "seampos",
                                               static_cast<std::uint16_t>(i));
        ASSERT_EQ(::write(tap.fd, b.data(), b.size()), static_cast<ssize_t>(b.size())) << std::strerror(errno);
        for (std::uint8_t sub : {4, 5, 13}) {  // probe request/response, action: the BPF drops them
            auto other = seampos::test::radiotap_frame(sub, ap, 0, "seampos");
            ASSERT_EQ(::write(tap.fd, other.data(), other.size()), static_cast<ssize_t>(other.size()));
        }
    }
    drain(src, sink, kBeacons);
    const std::int64_t after = mono_ns();
    ASSERT_EQ(sink.beacons.size(), static_cast<std::size_t>(kBeacons));
    std::int64_t last = 0;
    for (int i = 0; i < kBeacons; ++i) {
        const auto& b = sink.beacons[static_cast<std::size_t>(i)];
        EXPECT_EQ(b.bssid[5], i);
        EXPECT_EQ(b.tsf_us, 1'000'000ULL * static_cast<unsigned>(i));
        EXPECT_EQ(b.ssid, "seampos");
        EXPECT_EQ(b.device, "wifi0");
        const std::int64_t t = hal::to_ns(b.t_rx);
        // The realtime/monotonic mapping is good to far better than a millisecond.
        EXPECT_GE(t, before - 1'000'000);
        EXPECT_LE(t, after + 1'000'000);
        EXPECT_GE(t, last);
        last = t;
    }
    // The decoder saw the beacons only: the kernel filter dropped everything else.
    EXPECT_EQ(src.frame_counters().frames, static_cast<std::uint64_t>(kBeacons));
    EXPECT_EQ(src.frame_counters().not_beacon, 0u);
}

TEST(MonitorTap, RegistryBuildsItAndTeardownRestoresTheInterface) {
    REQUIRE_TAP(tap);
    Sink sink;
    seampos::drivers::DriverSpec spec{"wifi-monitor", "wifiX", {{"interface", tap.name}, {"create", "false"}}};
    {
        auto src = seampos::drivers::make_source(spec, sink, nullptr);
        src->on_wake(hal::mono_from_ns(mono_ns()));
        ASSERT_GE(src->fd(), 0);
        EXPECT_EQ(src->name(), "wifi-monitor:wifiX");
        EXPECT_EQ(::if_nametoindex(tap.name.c_str()) != 0, true);
    }
    // It was down before the source brought it up, so it is down again (and still exists).
    ifreq ifr{};
    std::strncpy(ifr.ifr_name, tap.name.c_str(), IFNAMSIZ - 1);
    const int s = ::socket(AF_INET, SOCK_DGRAM, 0);
    ASSERT_EQ(::ioctl(s, SIOCGIFFLAGS, &ifr), 0);
    ::close(s);
    EXPECT_EQ(ifr.ifr_flags & IFF_UP, 0);
    spec.options["bogus"] = "1";
    EXPECT_THROW(seampos::drivers::make_source(spec, sink, nullptr), seampos::drivers::DriverOptionError);
    spec.options.erase("bogus");
    spec.options["channel"] = "1,200";
    EXPECT_THROW(seampos::drivers::make_source(spec, sink, nullptr), seampos::drivers::DriverOptionError);
}

TEST(MonitorTap, MissingInterfaceIsReportedLostOnceAndRetried) {
    Sink sink;
    wifi::MonitorOptions o;
    o.interface = "seampos-nope0";
    wifi::MonitorSource src(o, sink, nullptr);
    src.on_wake(hal::mono_from_ns(1'000'000'000));
    EXPECT_FALSE(src.is_open());
    ASSERT_EQ(sink.events.size(), 1u);
    EXPECT_EQ(sink.events[0].kind, hal::SourceEvent::Kind::Lost);
    ASSERT_TRUE(src.wake_at());
    EXPECT_GT(hal::to_ns(*src.wake_at()), 1'000'000'000);
    src.on_wake(*src.wake_at());
    EXPECT_EQ(sink.events.size(), 1u);  // one Lost per outage
}

// Capture throughput through the TAP path (write + kernel + AF_PACKET + BPF +
// recvmsg + decode). A figure to report, not an assertion.
TEST(MonitorTap, CaptureThroughput) {
    REQUIRE_TAP(tap);
    Sink sink;
    wifi::MonitorOptions o;
    o.interface = tap.name;
    o.max_frames_per_read = 256;
    o.rcvbuf_bytes = 8 << 20;
    wifi::MonitorSource src(o, sink, nullptr);
    src.on_wake(hal::mono_from_ns(mono_ns()));
    ASSERT_TRUE(src.is_open());
    const auto frame = seampos::test::radiotap_frame(8, kAp, 123, "throughput-test");
    constexpr std::size_t kFrames = 100'000;
    constexpr std::size_t kBatch = 128;
    const auto t0 = std::chrono::steady_clock::now();
    std::size_t written = 0;
    while (written < kFrames) {
        for (std::size_t i = 0; i < kBatch; ++i, ++written) {
            if (::write(tap.fd, frame.data(), frame.size()) < 0) break;
        }
        while (src.frame_counters().beacons < written) {
            pollfd p{src.fd(), POLLIN, 0};
            if (::poll(&p, 1, 100) <= 0) break;  // a frame lost: do not wait for it
            src.on_readable(hal::mono_from_ns(mono_ns()));
        }
        sink.beacons.clear();
    }
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const auto received = src.frame_counters().beacons;
    std::printf("[monitor-tap] %zu frames of %zu bytes written, %llu beacons captured in %.3f s: %.0f frames/s "
                "(kernel drops %llu)\n",
                written, frame.size(), static_cast<unsigned long long>(received), s,
                static_cast<double>(received) / s,
                static_cast<unsigned long long>(src.counters()[7].value));
    EXPECT_GT(received, kFrames / 2);
}
