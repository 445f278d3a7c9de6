// HCI encoders, the vendor ranging report and the btsnoop container, byte by byte
// against the layouts of docs/sim-bt.md.
#include <gtest/gtest.h>

#include "tools/sim/bt_hci.hpp"

namespace bt = seampos::sim::bt;

namespace {

bt::BdAddr addr(const char* text) {
    const auto a = bt::BdAddr::parse(text);
    EXPECT_TRUE(a.has_value()) << text;
    return a.value_or(bt::BdAddr{});
}

TEST(BtHci, ConnectionCompleteIsH4EventWithLittleEndianFields) {
    const bt::Bytes got = bt::evt_connection_complete(0x0102, addr("00:5E:A0:11:22:33"));
    const bt::Bytes want{0x04, 0x03, 11, 0x00, 0x02, 0x01, 0x33, 0x22, 0x11, 0xA0, 0x5E, 0x00, 0x01, 0x00};
    EXPECT_EQ(got, want);
}

TEST(BtHci, DisconnectionAndRoleChange) {
    EXPECT_EQ(bt::evt_disconnection_complete(0x0003, 0x08), (bt::Bytes{0x04, 0x05, 4, 0x00, 0x03, 0x00, 0x08}));
    EXPECT_EQ(bt::evt_role_change(addr("01:02:03:04:05:06"), bt::kRoleSlave),
              (bt::Bytes{0x04, 0x12, 8, 0x00, 6, 5, 4, 3, 2, 1, 0x01}));
}

TEST(BtHci, CommandsCarryOgfOcfOpcodes) {
    EXPECT_EQ(bt::kOpReadClock, 0x1407);
    EXPECT_EQ(bt::kOpReadRssi, 0x1405);
    EXPECT_EQ(bt::cmd_read_clock(0x0001, 1), (bt::Bytes{0x01, 0x07, 0x14, 3, 0x01, 0x00, 0x01}));
    EXPECT_EQ(bt::cmd_read_rssi(0x0002), (bt::Bytes{0x01, 0x05, 0x14, 2, 0x02, 0x00}));
    EXPECT_EQ(bt::cmd_read_bd_addr(), (bt::Bytes{0x01, 0x09, 0x10, 0}));
}

TEST(BtHci, CommandCompleteReturnParameters) {
    EXPECT_EQ(bt::evt_cc_read_rssi(0x0002, -87),
              (bt::Bytes{0x04, 0x0E, 7, 0x01, 0x05, 0x14, 0x00, 0x02, 0x00, static_cast<std::uint8_t>(-87)}));
    // the clock keeps only its 28 significant bits
    EXPECT_EQ(bt::evt_cc_read_clock(0x0001, 0xF1234567u, 1),
              (bt::Bytes{0x04, 0x0E, 12, 0x01, 0x07, 0x14, 0x00, 0x01, 0x00, 0x67, 0x45, 0x23, 0x01, 0x01, 0x00}));
}

TEST(BtHci, RangingReportHasDocumentedSizeAndRoundTrips) {
    bt::RangingReport r;
    r.peer = addr("00:5E:A0:00:00:07");
    r.handle = 3;
    r.role = bt::kRoleMaster;
    r.method = bt::RangingMethod::HopSync;
    r.sequence = 0x01020304;
    r.t1_gnss_ns = 1'428'912'000'123'456'789;
    r.t3_gnss_ns = r.t1_gnss_ns + 625'000 + 35'000 + 33;
    r.processing_delay_ns = 35'000;
    r.tof_half_ns = 66;
    r.rssi_dbm = -71;
    r.range_mm = 9893;
    r.variance_cm2 = 11'000;
    const bt::Bytes e = bt::evt_ranging_report(r);
    ASSERT_EQ(e.size(), 3 + bt::kRangingPayloadBytes);
    EXPECT_EQ(e[0], 0x04);
    EXPECT_EQ(e[1], 0xFF);
    EXPECT_EQ(e[2], bt::kRangingPayloadBytes);
    EXPECT_EQ(e[3], 0x53);
    EXPECT_EQ(e[4], 1);
    EXPECT_EQ(e[3 + 12], 0x04);  // sequence, little-endian
    const auto back = bt::parse_ranging_report(e.data() + 3, e.size() - 3);
    ASSERT_TRUE(back);
    EXPECT_EQ(*back, r);
    bt::Bytes wrong = e;
    wrong[4] = 2;  // a later layout version is not read as version 1
    EXPECT_FALSE(bt::parse_ranging_report(wrong.data() + 3, wrong.size() - 3));
}

TEST(BtHci, BtsnoopHeaderRecordAndTimestampMapping) {
    bt::Bytes file;
    bt::append_btsnoop_header(file);
    const bt::Bytes want_header{'b', 't', 's', 'n', 'o', 'o', 'p', 0, 0, 0, 0, 1, 0, 0, 0x03, 0xEA};
    EXPECT_EQ(file, want_header);
    const std::int64_t t_mono_ns = 12'345'678'901'234;
    bt::append_btsnoop_record(file, t_mono_ns, bt::cmd_read_rssi(1));
    bt::append_btsnoop_record(file, t_mono_ns + 999, bt::evt_cc_read_rssi(1, -60));
    const auto records = bt::parse_btsnoop(file);
    ASSERT_TRUE(records);
    ASSERT_EQ(records->size(), 2u);
    EXPECT_EQ((*records)[0].flags, 2u);  // command, sent
    EXPECT_EQ((*records)[1].flags, 3u);  // event, received
    EXPECT_EQ((*records)[0].timestamp_us, 12'345'678'901 + bt::kBtsnoopEpochOffsetUs);
    EXPECT_EQ((*records)[1].timestamp_us, 12'345'678'902 + bt::kBtsnoopEpochOffsetUs);  // truncated to us
    EXPECT_EQ(bt::mono_ns_from_btsnoop_us((*records)[0].timestamp_us), 12'345'678'901'000);
    EXPECT_EQ((*records)[1].data, bt::evt_cc_read_rssi(1, -60));
    file.pop_back();
    EXPECT_FALSE(bt::parse_btsnoop(file));  // truncated record
}

}  // namespace
