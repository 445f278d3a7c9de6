// nl80211 message round trips: each request is built, parsed back with
// genlmsg_parse and an independent policy, and checked attribute by attribute;
// results are built the way the kernel builds them and parsed into WifiRange.
#include <gtest/gtest.h>
#include <linux/genetlink.h>
#include <netlink/attr.h>
#include <netlink/genl/genl.h>
#include <pcap/pcap.h>

#include <cmath>
#include <cstring>

#include "drivers/wifi/monitor_source.hpp"
#include "drivers/wifi/nl80211_msg.hpp"
#include "drivers/wifi/nl80211_pcap.hpp"
#include "nl80211_test_frames.hpp"

namespace nl = seampos::drivers::wifi::nl80211;
namespace wifi = seampos::drivers::wifi;
using seampos::hal::MacAddress;

namespace {

constexpr int kFamily = 0x1c;  // an arbitrary dynamic genl id
const MacAddress kAp{0x90, 0xca, 0xfa, 0x8b, 0x13, 0xb4};

struct Parsed {
    std::uint8_t cmd = 0;
    int flags = 0;
    std::vector<nlattr*> tb = std::vector<nlattr*>(NL80211_ATTR_MAX + 1, nullptr);
};

Parsed parse(nl_msg* msg) {
    Parsed p;
    nlmsghdr* h = nlmsg_hdr(msg);
    EXPECT_EQ(h->nlmsg_type, kFamily);
    p.flags = h->nlmsg_flags;
    p.cmd = static_cast<genlmsghdr*>(nlmsg_data(h))->cmd;
    EXPECT_EQ(genlmsg_parse(h, 0, p.tb.data(), NL80211_ATTR_MAX, nullptr), 0);
    return p;
}

std::vector<nlattr*> nested(nlattr* a, int max) {
    std::vector<nlattr*> tb(static_cast<std::size_t>(max) + 1, nullptr);
    EXPECT_NE(a, nullptr);
    if (a != nullptr) {
        EXPECT_EQ(nla_parse_nested(tb.data(), max, a, nullptr), 0);
    }
    return tb;
}

}  // namespace

TEST(Nl80211Msg, DumpsCarryTheDumpFlagAndTheSplitRequest) {
    auto w = nl::build_get_wiphy_dump(kFamily);
    auto pw = parse(w.get());
    EXPECT_EQ(pw.cmd, NL80211_CMD_GET_WIPHY);
    EXPECT_EQ(pw.flags & NLM_F_DUMP, NLM_F_DUMP);
    EXPECT_NE(pw.tb[NL80211_ATTR_SPLIT_WIPHY_DUMP], nullptr);
    auto i = nl::build_get_interface_dump(kFamily);
    auto pi = parse(i.get());
    EXPECT_EQ(pi.cmd, NL80211_CMD_GET_INTERFACE);
    EXPECT_EQ(pi.flags & NLM_F_DUMP, NLM_F_DUMP);
}

TEST(Nl80211Msg, NewMonitorInterface) {
    nl::MonitorFlags flags;
    flags.control = true;
    auto m = nl::build_new_monitor_interface(kFamily, 3, "seamon0", flags);
    auto p = parse(m.get());
    EXPECT_EQ(p.cmd, NL80211_CMD_NEW_INTERFACE);
    EXPECT_EQ(nla_get_u32(p.tb[NL80211_ATTR_WIPHY]), 3u);
    EXPECT_STREQ(nla_get_string(p.tb[NL80211_ATTR_IFNAME]), "seamon0");
    EXPECT_EQ(nla_get_u32(p.tb[NL80211_ATTR_IFTYPE]), static_cast<std::uint32_t>(NL80211_IFTYPE_MONITOR));
    auto f = nested(p.tb[NL80211_ATTR_MNTR_FLAGS], NL80211_MNTR_FLAG_MAX);
    EXPECT_NE(f[NL80211_MNTR_FLAG_OTHER_BSS], nullptr);
    EXPECT_NE(f[NL80211_MNTR_FLAG_CONTROL], nullptr);
    EXPECT_EQ(f[NL80211_MNTR_FLAG_FCSFAIL], nullptr);
    EXPECT_EQ(f[NL80211_MNTR_FLAG_ACTIVE], nullptr);
}

TEST(Nl80211Msg, DelInterfaceAndSetChannel) {
    auto d = nl::build_del_interface(kFamily, 42);
    auto pd = parse(d.get());
    EXPECT_EQ(pd.cmd, NL80211_CMD_DEL_INTERFACE);
    EXPECT_EQ(nla_get_u32(pd.tb[NL80211_ATTR_IFINDEX]), 42u);
    auto s = nl::build_set_channel(kFamily, 42, {5180, NL80211_CHAN_WIDTH_80, 5210});
    auto ps = parse(s.get());
    EXPECT_EQ(ps.cmd, NL80211_CMD_SET_WIPHY);
    EXPECT_EQ(nla_get_u32(ps.tb[NL80211_ATTR_IFINDEX]), 42u);
    EXPECT_EQ(nla_get_u32(ps.tb[NL80211_ATTR_WIPHY_FREQ]), 5180u);
    EXPECT_EQ(nla_get_u32(ps.tb[NL80211_ATTR_CHANNEL_WIDTH]), static_cast<std::uint32_t>(NL80211_CHAN_WIDTH_80));
    EXPECT_EQ(nla_get_u32(ps.tb[NL80211_ATTR_CENTER_FREQ1]), 5210u);
    // 20 MHz: the centre is the control frequency.
    auto s20 = nl::build_set_channel(kFamily, 42, {2437, NL80211_CHAN_WIDTH_20_NOHT, 0});
    EXPECT_EQ(nla_get_u32(parse(s20.get()).tb[NL80211_ATTR_CENTER_FREQ1]), 2437u);
}

TEST(Nl80211Msg, PeerMeasurementStartTree) {
    nl::FtmRequest req;
    req.ifindex = 7;
    req.timeout_ms = 500;
    nl::FtmPeer a;
    a.addr = kAp;
    a.channel = {5200, NL80211_CHAN_WIDTH_40, 5210};
    a.ftm.ftms_per_burst = 8;
    a.ftm.preamble = NL80211_PREAMBLE_VHT;
    a.get_ap_tsf = true;
    nl::FtmPeer b = a;
    b.addr[5] = 0x01;
    b.ftm.asap = false;
    req.peers = {a, b};
    auto m = nl::build_pmsr_start(kFamily, req);
    auto p = parse(m.get());
    EXPECT_EQ(p.cmd, NL80211_CMD_PEER_MEASUREMENT_START);
    EXPECT_EQ(nla_get_u32(p.tb[NL80211_ATTR_IFINDEX]), 7u);
    EXPECT_EQ(nla_get_u32(p.tb[NL80211_ATTR_TIMEOUT]), 500u);
    auto pm = nested(p.tb[NL80211_ATTR_PEER_MEASUREMENTS], NL80211_PMSR_ATTR_MAX);
    ASSERT_NE(pm[NL80211_PMSR_ATTR_PEERS], nullptr);
    nlattr* peer = nullptr;
    int rem = 0;
    int count = 0;
    nla_for_each_nested(peer, pm[NL80211_PMSR_ATTR_PEERS], rem) {
        const nl::FtmPeer& want = count == 0 ? a : b;
        auto tp = nested(peer, NL80211_PMSR_PEER_ATTR_MAX);
        ASSERT_EQ(nla_len(tp[NL80211_PMSR_PEER_ATTR_ADDR]), 6);
        EXPECT_EQ(std::memcmp(nla_data(tp[NL80211_PMSR_PEER_ATTR_ADDR]), want.addr.data(), 6), 0);
        auto ch = nested(tp[NL80211_PMSR_PEER_ATTR_CHAN], NL80211_ATTR_MAX);
        EXPECT_EQ(nla_get_u32(ch[NL80211_ATTR_WIPHY_FREQ]), 5200u);
        EXPECT_EQ(nla_get_u32(ch[NL80211_ATTR_CENTER_FREQ1]), 5210u);
        auto rq = nested(tp[NL80211_PMSR_PEER_ATTR_REQ], NL80211_PMSR_REQ_ATTR_MAX);
        EXPECT_NE(rq[NL80211_PMSR_REQ_ATTR_GET_AP_TSF], nullptr);
        auto data = nested(rq[NL80211_PMSR_REQ_ATTR_DATA], NL80211_PMSR_TYPE_MAX);
        auto ftm = nested(data[NL80211_PMSR_TYPE_FTM], NL80211_PMSR_FTM_REQ_ATTR_MAX);
        EXPECT_EQ(ftm[NL80211_PMSR_FTM_REQ_ATTR_ASAP] != nullptr, want.ftm.asap);
        EXPECT_EQ(nla_get_u8(ftm[NL80211_PMSR_FTM_REQ_ATTR_FTMS_PER_BURST]), 8);
        EXPECT_EQ(nla_get_u8(ftm[NL80211_PMSR_FTM_REQ_ATTR_NUM_FTMR_RETRIES]), 3);
        EXPECT_EQ(nla_get_u32(ftm[NL80211_PMSR_FTM_REQ_ATTR_PREAMBLE]),
                  static_cast<std::uint32_t>(NL80211_PREAMBLE_VHT));
        ++count;
    }
    EXPECT_EQ(count, 2);
}

TEST(Nl80211Msg, ResultRoundTripWithDistance) {
    nl::PmsrResult r;
    r.wiphy = 0;
    r.wdev = 0x100000001ULL;
    r.cookie = 77;
    nl::PmsrPeerResult peer;
    peer.addr = kAp;
    peer.host_time_boottime_ns = 123456789012ULL;
    peer.ap_tsf_us = 987654321ULL;
    nl::FtmResult f;
    f.num_ftmr_attempts = 8;
    f.num_ftmr_successes = 7;
    f.dist_avg_mm = 2692;
    f.dist_variance_mm2 = 631ULL * 631ULL;
    f.rssi_avg_half_dbm = -120;
    f.rtt_avg_ps = 17960;
    peer.ftm = f;
    r.peers = {peer};
    auto m = nl::build_pmsr_result(kFamily, r);
    const auto back = nl::parse_pmsr_result(m.get(), kFamily);
    ASSERT_TRUE(back);
    EXPECT_EQ(back->cookie, 77u);
    EXPECT_EQ(back->wdev, 0x100000001ULL);
    ASSERT_EQ(back->peers.size(), 1u);
    const auto& p = back->peers[0];
    EXPECT_EQ(p.addr, kAp);
    EXPECT_EQ(p.host_time_boottime_ns, 123456789012ULL);
    EXPECT_EQ(p.ap_tsf_us, 987654321ULL);
    EXPECT_TRUE(p.final);
    ASSERT_TRUE(p.ftm);
    EXPECT_EQ(p.ftm->rssi_avg_half_dbm, -120);
    EXPECT_EQ(p.ftm->num_bursts_exp, 0);  // the kernel always puts it
    const auto range = nl::to_wifi_range(p, "wifi0", seampos::hal::mono_from_ns(5));
    ASSERT_TRUE(range);
    EXPECT_DOUBLE_EQ(range->range_m, 2.692);
    EXPECT_DOUBLE_EQ(std::sqrt(range->range_var_m2), 0.631);
    EXPECT_EQ(range->rtt_ps, 17960);
    EXPECT_EQ(range->bursts_attempted, 8);
    EXPECT_EQ(range->bursts_successful, 7);
    EXPECT_EQ(seampos::hal::to_ns(range->t), 5);
    // The wrong family id is not ours.
    EXPECT_FALSE(nl::parse_pmsr_result(m.get(), kFamily + 1));
}

TEST(Nl80211Msg, RttOnlyResultGivesRttTimesHalfC) {
    nl::PmsrPeerResult peer;
    peer.addr = kAp;
    nl::FtmResult f;
    f.rtt_avg_ps = 66713;            // 10.000 m one way
    f.rtt_variance_ps2 = 1334ULL * 1334ULL;
    peer.ftm = f;
    auto m = nl::build_pmsr_result(kFamily, {{}, {}, {}, {peer}});
    const auto back = nl::parse_pmsr_result(nl::message_bytes(m.get()), kFamily);
    ASSERT_TRUE(back);
    const auto r = nl::to_wifi_range(back->peers.at(0), "wifi0", {});
    ASSERT_TRUE(r);
    EXPECT_NEAR(r->range_m, 66713e-12 * nl::kSpeedOfLightMps / 2, 1e-12);
    EXPECT_NEAR(r->range_m, 10.0, 1e-3);
    EXPECT_NEAR(std::sqrt(r->range_var_m2), 1334e-12 * nl::kSpeedOfLightMps / 2, 1e-12);
}

TEST(Nl80211Msg, FailedPeerCarriesItsReasonAndNoRange) {
    nl::PmsrPeerResult peer;
    peer.addr = kAp;
    peer.status = NL80211_PMSR_STATUS_FAILURE;
    nl::FtmResult f;
    f.fail_reason = NL80211_PMSR_FTM_FAILURE_PEER_BUSY;
    f.busy_retry_time_s = 3;
    f.dist_avg_mm = 1000;  // the kernel does not send this for a failure
    peer.ftm = f;
    auto m = nl::build_pmsr_result(kFamily, {{}, {}, {}, {peer}});
    const auto back = nl::parse_pmsr_result(m.get(), kFamily);
    ASSERT_TRUE(back);
    const auto& p = back->peers.at(0);
    EXPECT_EQ(p.ftm->fail_reason, static_cast<std::uint32_t>(NL80211_PMSR_FTM_FAILURE_PEER_BUSY));
    EXPECT_EQ(p.ftm->busy_retry_time_s, 3u);
    EXPECT_FALSE(p.ftm->dist_avg_mm);
    EXPECT_FALSE(nl::to_wifi_range(p, "wifi0", {}));
}

TEST(Nl80211Msg, NoVarianceMeansNaNNotZero) {
    nl::PmsrPeerResult peer;
    nl::FtmResult f;
    f.dist_avg_mm = 5000;
    peer.ftm = f;
    const auto r = nl::to_wifi_range(peer, "d", {});
    ASSERT_TRUE(r);
    EXPECT_TRUE(std::isnan(r->range_var_m2));
    f.dist_spread_mm = 400;
    peer.ftm = f;
    EXPECT_DOUBLE_EQ(nl::to_wifi_range(peer, "d", {})->range_var_m2, 0.04);
}

TEST(Nl80211Msg, TruncatedAndCorruptMessagesAreRejected) {
    nl::PmsrPeerResult peer;
    peer.addr = kAp;
    nl::FtmResult f;
    f.dist_avg_mm = 1234;
    peer.ftm = f;
    auto m = nl::build_pmsr_result(kFamily, {{}, {}, {}, {peer}});
    const auto bytes = nl::message_bytes(m.get());
    std::vector<std::uint8_t> copy(bytes.begin(), bytes.end());
    ASSERT_TRUE(nl::parse_pmsr_result(copy, kFamily));
    // Every shorter prefix: nlmsg_len then exceeds the buffer, so nothing parses.
    for (std::size_t n = 0; n < copy.size(); ++n) {
        EXPECT_FALSE(nl::parse_pmsr_result(std::span(copy.data(), n), kFamily)) << n;
    }
    // A header that claims less than its own size.
    auto bad = copy;
    bad[0] = 8;
    bad[1] = bad[2] = bad[3] = 0;
    EXPECT_FALSE(nl::parse_pmsr_result(bad, kFamily));
}

TEST(Nl80211Msg, InterfaceAndPhyReplies) {
    // Build what the kernel sends for GET_INTERFACE / NEW_WIPHY with libnl directly.
    nl::NlMsg i(nlmsg_alloc());
    genlmsg_put(i.get(), 0, 0, kFamily, 0, 0, NL80211_CMD_NEW_INTERFACE, 0);
    nla_put_u32(i.get(), NL80211_ATTR_IFINDEX, 9);
    nla_put_string(i.get(), NL80211_ATTR_IFNAME, "mon0");
    nla_put_u32(i.get(), NL80211_ATTR_WIPHY, 1);
    nla_put_u32(i.get(), NL80211_ATTR_IFTYPE, NL80211_IFTYPE_MONITOR);
    nla_put(i.get(), NL80211_ATTR_MAC, 6, kAp.data());
    const auto iface = nl::parse_interface(i.get());
    ASSERT_TRUE(iface);
    EXPECT_EQ(iface->ifindex, 9u);
    EXPECT_EQ(iface->name, "mon0");
    EXPECT_EQ(iface->mac, kAp);
    EXPECT_EQ(iface->iftype, static_cast<std::uint32_t>(NL80211_IFTYPE_MONITOR));

    nl::NlMsg w(nlmsg_alloc());
    genlmsg_put(w.get(), 0, 0, kFamily, 0, 0, NL80211_CMD_NEW_WIPHY, 0);
    nla_put_u32(w.get(), NL80211_ATTR_WIPHY, 1);
    nla_put_string(w.get(), NL80211_ATTR_WIPHY_NAME, "phy1");
    nlattr* types = nla_nest_start(w.get(), NL80211_ATTR_SUPPORTED_IFTYPES);
    nla_put_flag(w.get(), NL80211_IFTYPE_MONITOR);
    nla_nest_end(w.get(), types);
    nlattr* bands = nla_nest_start(w.get(), NL80211_ATTR_WIPHY_BANDS);
    nlattr* band = nla_nest_start(w.get(), NL80211_BAND_2GHZ);
    nlattr* freqs = nla_nest_start(w.get(), NL80211_BAND_ATTR_FREQS);
    for (int k = 0; k < 3; ++k) {
        nlattr* f = nla_nest_start(w.get(), k);
        nla_put_u32(w.get(), NL80211_FREQUENCY_ATTR_FREQ, static_cast<std::uint32_t>(2412 + 5 * k));
        if (k == 1) nla_put_flag(w.get(), NL80211_FREQUENCY_ATTR_DISABLED);
        nla_nest_end(w.get(), f);
    }
    nla_nest_end(w.get(), freqs);
    nla_nest_end(w.get(), band);
    nla_nest_end(w.get(), bands);
    std::vector<nl::Phy> phys;
    ASSERT_TRUE(nl::merge_phy(w.get(), phys));
    ASSERT_TRUE(nl::merge_phy(w.get(), phys));  // a split dump repeats the index: merged
    ASSERT_EQ(phys.size(), 1u);
    EXPECT_EQ(phys[0].name, "phy1");
    EXPECT_TRUE(phys[0].supports_monitor);
    EXPECT_FALSE(phys[0].ftm_initiator);
    EXPECT_EQ(phys[0].freqs_mhz, (std::vector<int>{2412, 2422}));
    EXPECT_FALSE(nl::merge_phy(i.get(), phys));  // an interface is not a phy
}

TEST(Nl80211Channels, NumbersAndFrequencies) {
    EXPECT_EQ(nl::channel_to_freq_mhz(1), 2412);
    EXPECT_EQ(nl::channel_to_freq_mhz(13), 2472);
    EXPECT_EQ(nl::channel_to_freq_mhz(14), 2484);
    EXPECT_EQ(nl::channel_to_freq_mhz(36), 5180);
    EXPECT_EQ(nl::channel_to_freq_mhz(165), 5825);
    EXPECT_FALSE(nl::channel_to_freq_mhz(0));
    EXPECT_FALSE(nl::channel_to_freq_mhz(20));
    for (int ch : {1, 6, 11, 14, 36, 100, 165}) EXPECT_EQ(nl::freq_to_channel(*nl::channel_to_freq_mhz(ch)), ch);
    EXPECT_FALSE(nl::freq_to_channel(2413));
    const auto plan = wifi::parse_channel_list("1, 6,11,5180");
    ASSERT_EQ(plan.size(), 4u);
    EXPECT_EQ(plan[0].freq_mhz, 2412);
    EXPECT_EQ(plan[2].freq_mhz, 2462);
    EXPECT_EQ(plan[3].freq_mhz, 5180);
    EXPECT_THROW(wifi::parse_channel_list("1,,6"), std::invalid_argument);
    EXPECT_THROW(wifi::parse_channel_list("15"), std::invalid_argument);
    EXPECT_THROW(wifi::parse_channel_list("2413"), std::invalid_argument);
}

// The beacon filter run by libpcap's userspace BPF interpreter (same classic-BPF
// semantics as the kernel's, including "out-of-bounds load = drop").
TEST(MonitorBpf, PassesBeaconsOnly) {
    auto prog = wifi::beacon_filter(65535);
    static_assert(sizeof(bpf_insn) == sizeof(sock_filter));
    const auto* insns = reinterpret_cast<const bpf_insn*>(prog.data());
    auto run = [&](const std::vector<std::uint8_t>& f) {
        return bpf_filter(insns, f.data(), static_cast<u_int>(f.size()), static_cast<u_int>(f.size()));
    };
    auto beacon = seampos::test::radiotap_frame(8, kAp, 1, "x");
    EXPECT_EQ(run(beacon), 65535u);
    EXPECT_EQ(run(seampos::test::radiotap_frame(4, kAp, 1, "x")), 0u);  // probe request
    EXPECT_EQ(run(seampos::test::radiotap_frame(5, kAp, 1, "x")), 0u);  // probe response
    // A longer radiotap header (high length byte used): 0x0108 = 264 bytes.
    std::vector<std::uint8_t> longhdr(264, 0);
    longhdr[2] = 0x08;
    longhdr[3] = 0x01;
    longhdr.insert(longhdr.end(), beacon.begin() + 8, beacon.end());
    EXPECT_EQ(run(longhdr), 65535u);
    longhdr[264] = 0x88;  // QoS data
    EXPECT_EQ(run(longhdr), 0u);
    // Length pointing past the end, and too short to hold the length.
    auto past = beacon;
    past[2] = 0xff;
    EXPECT_EQ(run(past), 0u);
    EXPECT_EQ(run({0, 0, 8}), 0u);
}
