// The seampos vendor IE and the simulator's whole frame, decoded by the driver:
// tools/sim/wifi_frame.hpp encodes, drivers/wifi decodes, every field survives.
#include <gtest/gtest.h>

#include <limits>

#include "drivers/wifi/beacon.hpp"
#include "drivers/wifi/monitor_frame.hpp"
#include "tools/sim/wifi_frame.hpp"

namespace {

using namespace seampos;

TEST(SimRoundTrip, ConstantsAgreeWithTheSimulator) {
    EXPECT_EQ(drivers::wifi::kSeamposOui, sim::kSeamposOui);
    EXPECT_EQ(drivers::wifi::kSeamposTxTimeType, sim::kTxTimeIeType);
    EXPECT_EQ(drivers::wifi::kSeamposTxTimeVersion, sim::kTxTimeIeVersion);
}

TEST(SimRoundTrip, EveryFieldSurvives) {
    for (const std::int64_t tx : {std::int64_t{0}, std::int64_t{1'700'000'000'123'456'789}, std::int64_t{-42},
                                  std::numeric_limits<std::int64_t>::max()}) {
        sim::RadiotapFields r;
        r.tsft_us = 123'456'789'012ULL;
        r.channel_freq_mhz = 5180;
        r.channel_flags = sim::channel_flags_for(5180);
        r.rate_500kbps = sim::beacon_rate_500kbps(5180);
        r.dbm_antsignal = -71;
        r.timestamp = 9'876'543'210ULL;
        r.timestamp_accuracy = 25;
        sim::BeaconFields b;
        b.bssid = sim::parse_mac("02:5E:A0:00:01:01");
        b.ssid = "seampos-ap-1";
        b.channel = 36;
        b.five_ghz = true;
        b.sequence = 4095;
        b.tsf_us = 0xFEDC'BA98'7654'3210ULL;
        b.beacon_interval_tu = 100;
        b.tx_time_ns = tx;
        drivers::wifi::FrameCounters c;
        const auto got = drivers::wifi::decode_monitor_frame(sim::encode_frame(r, b), hal::mono_from_ns(5), "d", c);
        ASSERT_TRUE(got) << "frames " << c.frames << " bad_fcs " << c.bad_fcs << " truncated " << c.truncated;
        EXPECT_EQ(got->t_tx_ap, hal::ap_tsf_from_ns(tx));
        EXPECT_EQ(got->tsf_us, b.tsf_us);
        EXPECT_EQ(got->ssid, b.ssid);
        EXPECT_EQ(got->bssid, b.bssid);
        EXPECT_EQ(got->sequence, 4095);
        EXPECT_EQ(got->ds_channel, 36);
        EXPECT_EQ(got->freq_mhz, 5180);
        EXPECT_EQ(got->signal_dbm, -71);
        EXPECT_EQ(got->rate_mbps, 6.0);
        EXPECT_EQ(got->rx_tsft_us, r.tsft_us);
        ASSERT_TRUE(got->rx_timestamp);
        EXPECT_EQ(got->rx_timestamp->value_ns, 9'876'543'210);
        EXPECT_EQ(got->rx_timestamp->accuracy, 25);
        EXPECT_EQ(c.bad_vendor_ie, 0U);
    }
}

TEST(SimRoundTrip, WithoutTheIeThereIsNoTransmitTime) {
    sim::BeaconFields b;
    b.ssid = "x";
    drivers::wifi::FrameCounters c;
    const auto got = drivers::wifi::decode_monitor_frame(sim::encode_frame({}, b), {}, "d", c);
    ASSERT_TRUE(got);
    EXPECT_FALSE(got->t_tx_ap);
}

}  // namespace
