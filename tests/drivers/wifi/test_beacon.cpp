// 802.11 beacon decoder and the monitor-frame path (radiotap + beacon + FCS)
// on hand-built frames: fields, elements, the seampos IE, and every way a
// frame is dropped and counted.
#include <gtest/gtest.h>

#include <zlib.h>

#include <string>
#include <vector>

#include "drivers/wifi/beacon.hpp"
#include "drivers/wifi/monitor_frame.hpp"
#include "drivers/wifi/radiotap.hpp"

namespace {

using namespace seampos::drivers::wifi;
using Bytes = std::vector<std::uint8_t>;

void put(Bytes& b, std::uint64_t v, int n) {
    for (int i = 0; i < n; ++i) b.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
}

void ie(Bytes& b, std::uint8_t id, const Bytes& body) {
    b.push_back(id);
    b.push_back(static_cast<std::uint8_t>(body.size()));
    b.insert(b.end(), body.begin(), body.end());
}

Bytes seampos_ie_body(std::uint8_t version, std::int64_t t_ns, int extra = 0) {
    Bytes v{0x5A, 0x5E, 0xA0, kSeamposTxTimeType, version};
    put(v, static_cast<std::uint64_t>(t_ns), 8);
    for (int i = 0; i < extra; ++i) v.push_back(0);
    return v;
}

Bytes mpdu(const std::vector<std::pair<std::uint8_t, Bytes>>& elements, std::uint16_t fc = 0x0080) {
    Bytes b;
    put(b, fc, 2);
    put(b, 0, 2);
    for (int i = 0; i < 6; ++i) b.push_back(0xFF);
    const Bytes mac{0x02, 0x5E, 0xA0, 0x00, 0x01, 0x07};
    b.insert(b.end(), mac.begin(), mac.end());
    b.insert(b.end(), mac.begin(), mac.end());
    put(b, 0x0ABCU << 4, 2);
    put(b, 0x0123'4567'89AB'CDEFULL, 8);  // TSF
    put(b, 100, 2);
    put(b, 0x0431, 2);
    for (const auto& [id, body] : elements) ie(b, id, body);
    return b;
}

Bytes standard_mpdu(std::int64_t tx_ns = 987'654'321'000) {
    return mpdu({{kIeSsid, Bytes{'l', 'a', 'b'}},
                 {kIeSupportedRates, Bytes{0x82, 0x84, 0x8B, 0x96}},
                 {kIeDsParameterSet, Bytes{6}},
                 {kIeVendorSpecific, Bytes{0x00, 0x50, 0xF2, 0x02, 0x01}},
                 {kIeVendorSpecific, seampos_ie_body(kSeamposTxTimeVersion, tx_ns)}});
}

// radiotap: TSFT, FLAGS, RATE, CHANNEL, DBM_ANTSIGNAL (24 bytes).
Bytes radiotap(std::uint8_t flags) {
    Bytes b{0, 0, 24, 0};
    put(b, 0x2F, 4);
    put(b, 5'000'000'000ULL, 8);
    b.push_back(flags);
    b.push_back(12);  // 6 Mb/s
    put(b, 5180, 2);
    put(b, 0x0140, 2);
    b.push_back(static_cast<std::uint8_t>(-47));
    b.push_back(0);  // trailing pad inside it_len
    return b;
}

Bytes frame(const Bytes& m, std::uint8_t flags = kRtFlagFcsAtEnd) {
    Bytes f = radiotap(flags);
    f.insert(f.end(), m.begin(), m.end());
    if ((flags & kRtFlagFcsAtEnd) != 0) {
        const uLong crc = crc32(crc32(0L, Z_NULL, 0), m.data(), static_cast<uInt>(m.size()));
        put(f, crc, 4);
    }
    return f;
}

TEST(Beacon, FixedFieldsAndElements) {
    const Bytes m = standard_mpdu();
    const auto r = decode_beacon(m);
    ASSERT_TRUE(r.ok()) << to_string(r.status);
    const auto& b = r.beacon;
    EXPECT_EQ(b.tsf_us, 0x0123'4567'89AB'CDEFULL);
    EXPECT_EQ(b.beacon_interval_tu, 100);
    EXPECT_EQ(b.capability, 0x0431);
    EXPECT_EQ(b.sequence(), 0x0ABC);
    EXPECT_EQ(b.bssid, (seampos::hal::MacAddress{0x02, 0x5E, 0xA0, 0x00, 0x01, 0x07}));
    EXPECT_EQ(b.destination[0], 0xFF);
    EXPECT_EQ(b.ssid, "lab");
    EXPECT_EQ(b.ds_channel, 6);
    EXPECT_EQ(b.rates_500kbps, (std::vector<std::uint8_t>{0x82, 0x84, 0x8B, 0x96}));
    EXPECT_EQ(b.element_count, 5U);
    ASSERT_EQ(b.vendor_ies.size(), 2U);
    EXPECT_EQ(b.vendor_ies[0].oui, (std::array<std::uint8_t, 3>{0x00, 0x50, 0xF2}));
    EXPECT_EQ(b.tx_time_ie, TxTimeIe::Valid);
    EXPECT_EQ(b.t_tx_ap, seampos::hal::ap_tsf_from_ns(987'654'321'000));
}

TEST(Beacon, SeamposIeNegativeTimeAndBadForms) {
    EXPECT_EQ(decode_beacon(standard_mpdu(-5)).beacon.t_tx_ap, seampos::hal::ap_tsf_from_ns(-5));
    const auto wrong_version = decode_beacon(mpdu({{kIeVendorSpecific, seampos_ie_body(2, 7)}}));
    ASSERT_TRUE(wrong_version.ok());
    EXPECT_EQ(wrong_version.beacon.tx_time_ie, TxTimeIe::BadVersion);
    EXPECT_FALSE(wrong_version.beacon.t_tx_ap);
    const auto long_ie = decode_beacon(mpdu({{kIeVendorSpecific, seampos_ie_body(1, 7, 1)}}));
    EXPECT_EQ(long_ie.beacon.tx_time_ie, TxTimeIe::BadLength);
    const auto short_ie = decode_beacon(mpdu({{kIeVendorSpecific, Bytes{0x5A, 0x5E, 0xA0, 0x01}}}));
    EXPECT_EQ(short_ie.beacon.tx_time_ie, TxTimeIe::BadLength);
    const auto other_type = decode_beacon(mpdu({{kIeVendorSpecific, Bytes{0x5A, 0x5E, 0xA0, 0x09, 1}}}));
    EXPECT_EQ(other_type.beacon.tx_time_ie, TxTimeIe::Absent);
}

TEST(Beacon, OtherFramesAndTruncation) {
    EXPECT_EQ(decode_beacon(mpdu({}, 0x0050)).status, BeaconStatus::NotBeacon);  // probe response
    EXPECT_EQ(decode_beacon(mpdu({}, 0x0081)).status, BeaconStatus::NotBeacon);  // protocol version 1
    EXPECT_EQ(decode_beacon(mpdu({})).status, BeaconStatus::Ok);                 // no elements at all
    EXPECT_EQ(decode_beacon(Bytes{0x80}).status, BeaconStatus::Truncated);
    Bytes m = standard_mpdu();
    m.push_back(kIeSsid);  // an element header cut after its ID
    EXPECT_EQ(decode_beacon(m).status, BeaconStatus::Truncated);
}

TEST(Beacon, HtControlShiftsTheFixedFields) {
    Bytes m = mpdu({{kIeSsid, Bytes{'x'}}}, 0x8080);
    m.insert(m.begin() + 24, {0xDE, 0xAD, 0xBE, 0xEF});
    const auto r = decode_beacon(m);
    ASSERT_TRUE(r.ok());
    EXPECT_EQ(r.beacon.tsf_us, 0x0123'4567'89AB'CDEFULL);
    EXPECT_EQ(r.beacon.ssid, "x");
}

TEST(MonitorFrame, BeaconThroughRadiotapWithFcs) {
    FrameCounters c;
    const auto b = decode_monitor_frame(frame(standard_mpdu()), seampos::hal::MonoTime{std::chrono::nanoseconds(77)},
                                        "dev0", c);
    ASSERT_TRUE(b);
    EXPECT_EQ(b->device, "dev0");
    EXPECT_EQ(b->t_rx.time_since_epoch().count(), 77);
    EXPECT_EQ(b->rx_tsft_us, 5'000'000'000ULL);
    EXPECT_EQ(b->freq_mhz, 5180);
    EXPECT_EQ(b->signal_dbm, -47);
    EXPECT_EQ(b->rate_mbps, 6.0);
    EXPECT_EQ(b->ssid, "lab");
    EXPECT_EQ(b->t_tx_ap, seampos::hal::ap_tsf_from_ns(987'654'321'000));
    EXPECT_EQ(b->sequence, 0x0ABC);
    EXPECT_EQ(c.frames, 1U);
    EXPECT_EQ(c.beacons, 1U);
}

TEST(MonitorFrame, EveryDropIsCountedOnce) {
    FrameCounters c;
    const seampos::hal::MonoTime t{};
    Bytes corrupt = frame(standard_mpdu());
    corrupt[38] ^= 0x01;  // one bit flipped inside the MPDU
    EXPECT_FALSE(decode_monitor_frame(corrupt, t, "d", c));
    EXPECT_FALSE(decode_monitor_frame(frame(standard_mpdu(), kRtFlagFcsAtEnd | kRtFlagBadFcs), t, "d", c));
    EXPECT_FALSE(decode_monitor_frame(frame(mpdu({}, 0x0050)), t, "d", c));
    EXPECT_FALSE(decode_monitor_frame(Bytes{0, 0, 40, 0}, t, "d", c));
    Bytes cut = standard_mpdu();
    cut.resize(30);
    EXPECT_FALSE(decode_monitor_frame(frame(cut, 0), t, "d", c));
    EXPECT_TRUE(decode_monitor_frame(frame(mpdu({{kIeVendorSpecific, seampos_ie_body(3, 1)}})), t, "d", c));
    EXPECT_EQ(c.frames, 6U);
    EXPECT_EQ(c.bad_fcs, 2U);
    EXPECT_EQ(c.not_beacon, 1U);
    EXPECT_EQ(c.bad_radiotap, 1U);
    EXPECT_EQ(c.truncated, 1U);
    EXPECT_EQ(c.beacons, 1U);
    EXPECT_EQ(c.bad_vendor_ie, 1U);
}

TEST(MonitorFrame, EveryPrefixIsDroppedAndCounted) {
    const Bytes full = frame(standard_mpdu());
    FrameCounters c;
    for (std::size_t n = 0; n < full.size(); ++n) {
        const Bytes prefix(full.begin(), full.begin() + static_cast<std::ptrdiff_t>(n));
        EXPECT_FALSE(decode_monitor_frame(prefix, {}, "d", c)) << n;
    }
    EXPECT_EQ(c.frames, full.size());
    EXPECT_EQ(c.beacons, 0U);
    EXPECT_EQ(c.bad_radiotap + c.truncated + c.bad_fcs + c.not_beacon, full.size());
    EXPECT_TRUE(decode_monitor_frame(full, {}, "d", c));
}

}  // namespace
