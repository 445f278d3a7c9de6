// wifi.pcap in a recording: its frames are replayed through decode_monitor_frame
// at their recorded (device CLOCK_MONOTONIC) times, merged with the other streams.
#include <gtest/gtest.h>

#include "drivers/replay/replay_source.hpp"
#include "tests/drivers/replay/support.hpp"
#include "tools/sim/wifi_frame.hpp"
#include "drivers/common/pcap_writer.hpp"

namespace seampos {
namespace {

using drivers::replay::ReplayOptions;
using drivers::replay::ReplaySource;

constexpr std::int64_t kS = 1'000'000'000;

std::vector<std::uint8_t> beacon_frame(std::uint16_t sequence, std::int64_t tx_ns) {
    sim::RadiotapFields r;
    r.tsft_us = 1000U + sequence;
    sim::BeaconFields b;
    b.bssid = sim::parse_mac("02:5E:A0:00:00:01");
    b.ssid = "rec";
    b.sequence = sequence;
    b.tsf_us = 5000U + sequence;
    b.tx_time_ns = tx_ns;
    return sim::encode_frame(r, b);
}

class WifiReplay : public ::testing::Test {
protected:
    void SetUp() override {
        test::write_file(dir_ / "recording.json",
                         R"({"format":"seampos-recording","version":1,)"
                         R"("devices":[{"id":"d","streams":["pps.csv","wifi.pcap"]}]})");
        test::write_file(dir_ / "d" / "pps.csv",
                         "t_assert_ns,sequence\n" + std::to_string(2 * kS) + ",1\n" + std::to_string(3 * kS) + ",2\n");
        drivers::PcapFileWriter w(dir_ / "d" / "wifi.pcap", drivers::kLinktypeRadiotap);
        w.write(1 * kS + 5, beacon_frame(1, 111));
        w.write(2 * kS + 7, beacon_frame(2, 222));
        auto bad = beacon_frame(3, 333);
        bad[50] ^= 0xFF;  // fails its FCS
        w.write(2 * kS + 9, bad);
        w.write(4 * kS, beacon_frame(4, 444));
        w.close();
    }
    test::TempDir dir_;
    test::CollectingSink sink_;
};

TEST_F(WifiReplay, BeaconsAtRecordedTimesInOrderWithPps) {
    ReplaySource src(dir_.path(), ReplayOptions{.rate = 1.0, .fast = true, .device = "", .max_records_per_wake = 64},
                     sink_);
    src.start(hal::mono_from_ns(1));
    while (!src.finished()) src.on_wake(hal::mono_from_ns(2));
    const auto beacons = sink_.of<hal::WifiBeacon>();
    ASSERT_EQ(beacons.size(), 3U);
    EXPECT_EQ(hal::to_ns(beacons[0].t_rx), 1 * kS + 5);
    EXPECT_EQ(hal::to_ns(beacons[1].t_rx), 2 * kS + 7);
    EXPECT_EQ(hal::to_ns(beacons[2].t_rx), 4 * kS);
    EXPECT_EQ(beacons[1].t_tx_ap, hal::ap_tsf_from_ns(222));
    EXPECT_EQ(beacons[2].tsf_us, 5004U);
    EXPECT_EQ(beacons[0].device, "d");
    // Timeline order: beacon 1, pps 1, beacon 2, (bad frame), pps 2, beacon 4.
    std::vector<char> order;
    for (const auto& m : sink_.all) {
        if (std::holds_alternative<hal::WifiBeacon>(m)) order.push_back('w');
        if (std::holds_alternative<hal::PpsEdge>(m)) order.push_back('p');
    }
    EXPECT_EQ(std::string(order.begin(), order.end()), "wpwpw");
    EXPECT_EQ(test::counter(src.counters(), "records"), 6U);
    EXPECT_EQ(test::counter(src.counters(), "wifi_frames"), 4U);
    EXPECT_EQ(test::counter(src.counters(), "wifi_beacons"), 3U);
    EXPECT_EQ(test::counter(src.counters(), "wifi_bad_fcs"), 1U);
}

TEST_F(WifiReplay, PacedByRecordedTime) {
    ReplaySource src(dir_.path(), ReplayOptions{.rate = 2.0, .fast = false, .device = "", .max_records_per_wake = 64},
                     sink_);
    const std::int64_t start = 100 * kS;
    src.start(hal::mono_from_ns(start));
    src.on_wake(hal::mono_from_ns(start));
    EXPECT_EQ(sink_.of<hal::WifiBeacon>().size(), 1U);
    // Beacon 2 is 1 s of recording after the first (0.5 s at rate 2), the last
    // 3 s - 5 ns after it (1.5 s - 2.5 ns).
    src.on_wake(hal::mono_from_ns(start + kS / 2 - 1));
    EXPECT_EQ(sink_.of<hal::WifiBeacon>().size(), 1U);
    src.on_wake(hal::mono_from_ns(start + 7 * kS / 5));
    EXPECT_EQ(sink_.of<hal::WifiBeacon>().size(), 2U);
    src.on_wake(hal::mono_from_ns(start + 3 * kS / 2));
    EXPECT_EQ(sink_.of<hal::WifiBeacon>().size(), 3U);
    EXPECT_TRUE(src.finished());
}

TEST_F(WifiReplay, ACorruptPcapIsARecordingError) {
    test::write_file(dir_ / "d" / "wifi.pcap", "garbage, not a pcap");
    EXPECT_THROW(ReplaySource(dir_.path(), ReplayOptions{}, sink_), drivers::replay::RecordingError);
}

}  // namespace
}  // namespace seampos
