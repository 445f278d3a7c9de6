// ftm.pcap: written with libpcap, read back by seampos, and decoded by tshark as
// netlink / generic netlink / nl80211 (tshark learns the family id from the
// controller record at the start).
#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

#include "drivers/wifi/nl80211_pcap.hpp"

namespace nl = seampos::drivers::wifi::nl80211;
namespace fs = std::filesystem;

namespace {

constexpr int kFamily = 0x21;

std::string run(const std::string& cmd) {
    std::string out;
    std::unique_ptr<FILE, int (*)(FILE*)> p(::popen(cmd.c_str(), "r"), ::pclose);
    if (!p) return out;
    std::array<char, 4096> buf{};
    while (std::fgets(buf.data(), buf.size(), p.get()) != nullptr) out += buf.data();
    return out;
}

fs::path write_sample(const std::string& name, bool with_family) {
    const fs::path f = fs::path(testing::TempDir()) / name;
    nl::FtmPcapWriter w(f);
    if (with_family) w.write(10, nl::message_bytes(nl::build_family_announcement(kFamily).get()));
    nl::PmsrPeerResult ok;
    ok.addr = {0x02, 0, 0, 0, 0, 1};
    nl::FtmResult fr;
    fr.dist_avg_mm = 4321;
    fr.dist_variance_mm2 = 90000;
    fr.rtt_avg_ps = 28826;
    ok.ftm = fr;
    nl::PmsrPeerResult failed = ok;
    failed.addr[5] = 2;
    failed.status = NL80211_PMSR_STATUS_TIMEOUT;
    w.write(2'000'000'123, nl::message_bytes(nl::build_pmsr_result(kFamily, {0, 1, 9, {ok}}).get()));
    w.write(2'100'000'000, nl::message_bytes(nl::build_pmsr_result(kFamily, {0, 1, 9, {failed}}).get()));
    return f;
}

}  // namespace

TEST(Nl80211Pcap, RoundTripKeepsTimesAndCountsFailures) {
    const auto f = write_sample("ftm.pcap", true);
    nl::FtmPcapCounters c;
    const auto ranges = nl::read_ftm_pcap(f, "dev0", c);
    ASSERT_EQ(ranges.size(), 1u);
    EXPECT_EQ(seampos::hal::to_ns(ranges[0].t), 2'000'000'123);
    EXPECT_DOUBLE_EQ(ranges[0].range_m, 4.321);
    EXPECT_DOUBLE_EQ(ranges[0].range_var_m2, 0.09);
    EXPECT_EQ(ranges[0].device, "dev0");
    EXPECT_EQ(c.records, 3u);
    EXPECT_EQ(c.results, 2u);
    EXPECT_EQ(c.failed_peers, 1u);
    EXPECT_EQ(c.bad_records, 0u);
}

TEST(Nl80211Pcap, WithoutTheFamilyRecordResultsAreBad) {
    const auto f = write_sample("ftm-nofamily.pcap", false);
    nl::FtmPcapCounters c;
    EXPECT_TRUE(nl::read_ftm_pcap(f, "dev0", c).empty());
    EXPECT_EQ(c.bad_records, 2u);
}

TEST(Nl80211Pcap, CookedHeaderLayout) {
    const std::array<std::uint8_t, 4> msg{1, 2, 3, 4};
    const auto p = nl::ftm_pcap_packet(msg);
    ASSERT_EQ(p.size(), 20u);
    EXPECT_EQ(p[1], 4);                        // PACKET_OUTGOING
    EXPECT_EQ((p[2] << 8) | p[3], 824);        // ARPHRD_NETLINK
    EXPECT_EQ((p[14] << 8) | p[15], 16);       // NETLINK_GENERIC
    EXPECT_EQ(p[16], 1);
    EXPECT_EQ(p[19], 4);
}

TEST(Nl80211Pcap, TsharkDecodesNl80211PeerMeasurements) {
    if (run("command -v tshark").empty()) {
        if (std::getenv("CI") != nullptr && std::string(std::getenv("CI")) == "true") FAIL() << "tshark missing";
        GTEST_SKIP() << "tshark not installed";
    }
    const auto f = write_sample("ftm-tshark.pcap", true);
    const std::string out = run("tshark -r '" + f.string() + "' -V 2>&1");
    std::printf("%s\n", out.substr(0, 6000).c_str());
    EXPECT_NE(out.find("Linux netlink"), std::string::npos);
    EXPECT_NE(out.find("nl80211"), std::string::npos);
    EXPECT_NE(out.find("PEER_MEASUREMENT_RESULT"), std::string::npos) << "tshark did not name the command";
}
