// The live FTM session source (drivers/wifi/ftm_source.hpp) on a fake transport:
// the schedule (one session per interval, no overlap, timeouts), the request it
// builds, results as libnl message buffers turned into WifiRange and tapped for
// the recording, and errors that are counted but never fatal.
#include <gtest/gtest.h>

#include <netlink/attr.h>
#include <netlink/genl/genl.h>

#include <cerrno>
#include <cstring>
#include <deque>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "drivers/registry.hpp"
#include "drivers/wifi/ftm_source.hpp"
#include "drivers/wifi/nl80211_pcap.hpp"
#include "drivers/wifi/nl80211_socket.hpp"
#include "tests/drivers/replay/support.hpp"

namespace seampos::drivers::wifi {
namespace {

namespace nl = nl80211;
using namespace std::chrono_literals;

constexpr int kFamily = 0x1b;
const hal::MacAddress kAp1{0x02, 0x5e, 0xa0, 0, 1, 1};
const hal::MacAddress kAp2{0x02, 0x5e, 0xa0, 0, 1, 2};

// What the fake kernel was sent and will answer.
struct FakeKernel {
    std::vector<std::vector<std::uint8_t>> requests;  // START messages as sent
    std::deque<int> start_errors;                     // next answers (0 = accept)
    std::deque<nl::NlMsg> inbox;                      // results waiting for receive()
    std::uint64_t next_cookie = 100;
    int opens = 0;
    int fail_opens = 0;  // the first N factory calls throw
};

class FakeTransport final : public FtmTransport {
public:
    explicit FakeTransport(FakeKernel& k) : k_(k) {}
    int family() const override { return kFamily; }
    int fd() const override { return -1; }
    std::vector<std::uint8_t> family_announcement() const override {
        const auto m = nl::build_family_announcement(kFamily);
        const auto b = nl::message_bytes(m.get());
        return {b.begin(), b.end()};
    }
    StartReply start(nl::NlMsg request) override {
        const auto b = nl::message_bytes(request.get());
        k_.requests.emplace_back(b.begin(), b.end());
        StartReply r;
        if (!k_.start_errors.empty()) {
            r.error = k_.start_errors.front();
            k_.start_errors.pop_front();
        }
        if (r.error == 0) r.cookie = k_.next_cookie++;
        return r;
    }
    void receive(const std::function<void(nl_msg*)>& on_message) override {
        while (!k_.inbox.empty()) {
            nl::NlMsg m = std::move(k_.inbox.front());
            k_.inbox.pop_front();
            on_message(m.get());
        }
    }

private:
    FakeKernel& k_;
};

struct Tap final : hal::RawTap {
    std::vector<std::pair<std::string, std::vector<std::uint8_t>>> records;
    void on_raw(std::string_view device, std::string_view stream, hal::MonoTime, std::span<const char> b) override {
        EXPECT_EQ(device, "ftm0");
        records.emplace_back(std::string(stream), std::vector<std::uint8_t>(b.begin(), b.end()));
    }
};

nl::PmsrPeerResult ok_peer(const hal::MacAddress& addr, std::int64_t rtt_ps) {
    nl::PmsrPeerResult p;
    p.addr = addr;
    nl::FtmResult f;
    f.rtt_avg_ps = rtt_ps;
    f.rtt_variance_ps2 = 1'000'000;
    f.num_ftmr_attempts = 8;
    f.num_ftmr_successes = 7;
    p.ftm = f;
    return p;
}

nl::NlMsg result(std::uint64_t cookie, std::vector<nl::PmsrPeerResult> peers) {
    return nl::build_pmsr_result(kFamily, nl::PmsrResult{0, 1, cookie, std::move(peers)});
}

nl::NlMsg complete(std::uint64_t cookie) {
    nl::NlMsg m(nlmsg_alloc());
    genlmsg_put(m.get(), 0, 0, kFamily, 0, 0, NL80211_CMD_PEER_MEASUREMENT_COMPLETE, 0);
    nla_put_u64(m.get(), NL80211_ATTR_COOKIE, cookie);
    return m;
}

class FtmSourceTest : public ::testing::Test {
protected:
    std::unique_ptr<FtmSource> make(hal::Duration interval = 1s, hal::Duration timeout = 500ms) {
        FtmOptions o;
        o.device = "ftm0";
        o.interface = "wlan9";
        o.targets = parse_ftm_targets("02:5e:a0:00:01:01@5180, 02:5E:A0:00:01:02@6");
        o.interval = interval;
        o.timeout = timeout;
        auto factory = [this]() -> std::unique_ptr<FtmTransport> {
            ++kernel_.opens;
            if (kernel_.opens <= kernel_.fail_opens) throw nl::Nl80211Error(-ENOENT, "nl80211 not available");
            return std::make_unique<FakeTransport>(kernel_);
        };
        return std::make_unique<FtmSource>(o, sink_, &tap_, factory, 7U);
    }
    static hal::MonoTime at(double s) { return hal::mono_from_ns(static_cast<std::int64_t>(s * 1e9)); }

    FakeKernel kernel_;
    test::CollectingSink sink_;
    Tap tap_;
};

TEST_F(FtmSourceTest, TargetsParseAndBadOnesAreNamed) {
    const auto t = parse_ftm_targets("02:5e:a0:00:01:01@5180,02:5e:a0:00:01:02@11");
    ASSERT_EQ(t.size(), 2U);
    EXPECT_EQ(t[0].addr, kAp1);
    EXPECT_EQ(t[0].channel.freq_mhz, 5180);
    EXPECT_EQ(t[1].channel.freq_mhz, 2462);
    EXPECT_EQ(t[1].channel.width, NL80211_CHAN_WIDTH_20);
    ASSERT_TRUE(t[1].ftm.preamble.has_value());
    for (const char* bad : {"", "02:5e:a0:00:01:01", "02:5e:a0:00:01@5180", "02:5e:a0:00:01:0g@5180",
                            "02:5e:a0:00:01:01@200", "02:5e:a0:00:01:01@5181", "02:5e:a0:00:01:01@1,"}) {
        EXPECT_THROW(parse_ftm_targets(bad), std::invalid_argument) << bad;
    }
}

TEST_F(FtmSourceTest, FirstSessionAtOpenThenOnePerInterval) {
    auto src = make();
    EXPECT_EQ(src->wake_at(), hal::MonoTime{});  // opens on the first wake-up
    src->on_wake(at(10.0));
    ASSERT_TRUE(src->is_open());
    ASSERT_EQ(kernel_.requests.size(), 1U);
    EXPECT_EQ(src->wake_at(), at(10.5));  // the session's timeout comes first
    kernel_.inbox.push_back(complete(100));
    src->on_readable(at(10.1));
    EXPECT_EQ(src->wake_at(), at(11.0));
    src->on_wake(at(10.9));
    EXPECT_EQ(kernel_.requests.size(), 1U);
    src->on_wake(at(11.0));
    EXPECT_EQ(kernel_.requests.size(), 2U);
    kernel_.inbox.push_back(complete(101));
    src->on_readable(at(11.2));
    // A stalled loop does not send the missed intervals in a burst.
    src->on_wake(at(15.3));
    EXPECT_EQ(kernel_.requests.size(), 3U);
    EXPECT_EQ(src->wake_at(), at(15.8));
    EXPECT_EQ(src->ftm_counters().requests, 3U);
    EXPECT_EQ(src->ftm_counters().completions, 2U);
    EXPECT_EQ(sink_.event_kinds(), std::vector<hal::SourceEvent::Kind>{hal::SourceEvent::Kind::Opened});
}

TEST_F(FtmSourceTest, RequestCarriesEveryTargetAndTheTimeout) {
    auto src = make();
    src->on_wake(at(1.0));
    ASSERT_EQ(kernel_.requests.size(), 1U);
    nl::NlMsg m = nl::message_from_bytes(kernel_.requests[0]);
    ASSERT_TRUE(m);
    nlmsghdr* h = nlmsg_hdr(m.get());
    EXPECT_EQ(h->nlmsg_type, kFamily);
    EXPECT_EQ(static_cast<const genlmsghdr*>(nlmsg_data(h))->cmd, NL80211_CMD_PEER_MEASUREMENT_START);
    nlattr* tb[NL80211_ATTR_MAX + 1] = {};
    ASSERT_EQ(genlmsg_parse(h, 0, tb, NL80211_ATTR_MAX, nullptr), 0);
    ASSERT_NE(tb[NL80211_ATTR_IFINDEX], nullptr);
    EXPECT_EQ(nla_get_u32(tb[NL80211_ATTR_IFINDEX]), 7U);
    ASSERT_NE(tb[NL80211_ATTR_TIMEOUT], nullptr);
    EXPECT_EQ(nla_get_u32(tb[NL80211_ATTR_TIMEOUT]), 500U);
    nlattr* pm[NL80211_PMSR_ATTR_MAX + 1] = {};
    ASSERT_EQ(nla_parse_nested(pm, NL80211_PMSR_ATTR_MAX, tb[NL80211_ATTR_PEER_MEASUREMENTS], nullptr), 0);
    std::vector<hal::MacAddress> addrs;
    std::vector<std::uint32_t> freqs;
    nlattr* peer = nullptr;
    int rem = 0;
    nla_for_each_nested(peer, pm[NL80211_PMSR_ATTR_PEERS], rem) {
        nlattr* p[NL80211_PMSR_PEER_ATTR_MAX + 1] = {};
        ASSERT_EQ(nla_parse_nested(p, NL80211_PMSR_PEER_ATTR_MAX, peer, nullptr), 0);
        hal::MacAddress a{};
        std::memcpy(a.data(), nla_data(p[NL80211_PMSR_PEER_ATTR_ADDR]), 6);
        addrs.push_back(a);
        nlattr* ch[NL80211_ATTR_MAX + 1] = {};
        ASSERT_EQ(nla_parse_nested(ch, NL80211_ATTR_MAX, p[NL80211_PMSR_PEER_ATTR_CHAN], nullptr), 0);
        freqs.push_back(nla_get_u32(ch[NL80211_ATTR_WIPHY_FREQ]));
    }
    EXPECT_EQ(addrs, (std::vector<hal::MacAddress>{kAp1, kAp2}));
    EXPECT_EQ(freqs, (std::vector<std::uint32_t>{5180, 2437}));
}

TEST_F(FtmSourceTest, ResultsBecomeRangesAndAreTappedAfterTheFamilyRecord) {
    auto src = make();
    src->on_wake(at(1.0));
    nl::PmsrPeerResult failed;
    failed.addr = kAp2;
    failed.status = NL80211_PMSR_STATUS_FAILURE;
    failed.ftm = nl::FtmResult{};
    failed.ftm->fail_reason = NL80211_PMSR_FTM_FAILURE_NO_RESPONSE;
    kernel_.inbox.push_back(result(100, {ok_peer(kAp1, 66'712)}));  // 10.0 m
    kernel_.inbox.push_back(result(100, {failed}));
    src->on_readable(at(1.03));
    const auto ranges = sink_.of<hal::WifiRange>();
    ASSERT_EQ(ranges.size(), 1U);
    EXPECT_EQ(ranges[0].device, "ftm0");
    EXPECT_EQ(ranges[0].bssid, kAp1);
    EXPECT_EQ(ranges[0].t, at(1.03));
    EXPECT_NEAR(ranges[0].range_m, 66'712e-12 * nl::kSpeedOfLightMps / 2.0, 1e-9);
    EXPECT_EQ(ranges[0].bursts_successful, 7);
    EXPECT_EQ(src->ftm_counters().results, 2U);
    EXPECT_EQ(src->ftm_counters().ranges, 1U);
    EXPECT_EQ(src->ftm_counters().failed_peers, 1U);
    // Recording: the family announcement first, then each result as received.
    ASSERT_EQ(tap_.records.size(), 3U);
    for (const auto& r : tap_.records) EXPECT_EQ(r.first, "ftm.pcap");
    EXPECT_EQ(nl::parse_family_announcement(tap_.records[0].second), kFamily);
    const auto back = nl::parse_pmsr_result(tap_.records[1].second, kFamily);
    ASSERT_TRUE(back);
    EXPECT_EQ(back->cookie, 100U);
    ASSERT_EQ(back->peers.size(), 1U);
    EXPECT_EQ(back->peers[0].ftm->rtt_avg_ps, 66'712);
}

TEST_F(FtmSourceTest, TimeoutsAndRefusalsAreCountedNeverFatal) {
    auto src = make(1s, 800ms);
    kernel_.start_errors = {0, -EBUSY};
    src->on_wake(at(0.0));                 // session 100 starts, never answers
    src->on_wake(at(0.8));                 // its timeout
    EXPECT_EQ(src->ftm_counters().timeouts, 1U);
    src->on_wake(at(1.0));                 // refused with EBUSY
    EXPECT_EQ(src->ftm_counters().request_errors, 1U);
    src->on_wake(at(2.0));                 // accepted again: cookie 101
    EXPECT_EQ(src->ftm_counters().requests, 2U);
    // A late answer of the abandoned session is still a range, counted as stale.
    kernel_.inbox.push_back(result(100, {ok_peer(kAp1, 40'000)}));
    kernel_.inbox.push_back(result(101, {ok_peer(kAp2, 50'000)}));
    // Not an FTM message at all: another family, then garbage nl80211.
    kernel_.inbox.push_back(nl::build_family_announcement(kFamily));
    src->on_readable(at(2.1));
    EXPECT_EQ(src->ftm_counters().stale_results, 1U);
    EXPECT_EQ(src->ftm_counters().ranges, 2U);
    EXPECT_EQ(src->ftm_counters().bad_messages, 1U);
    EXPECT_TRUE(src->is_open());
    EXPECT_EQ(test::counter(src->counters(), "timeouts"), 1U);
}

TEST_F(FtmSourceTest, AnIntervalDuringARunningSessionIsSkipped) {
    auto src = make(1s, 3s);
    src->on_wake(at(0.0));
    src->on_wake(at(1.0));
    src->on_wake(at(2.0));
    EXPECT_EQ(kernel_.requests.size(), 1U);
    EXPECT_EQ(src->ftm_counters().skipped_intervals, 2U);
    kernel_.inbox.push_back(complete(100));
    src->on_readable(at(2.5));
    src->on_wake(at(3.0));
    EXPECT_EQ(kernel_.requests.size(), 2U);
}

TEST_F(FtmSourceTest, NoNl80211IsLostThenRetriedWithBackoff) {
    kernel_.fail_opens = 2;
    auto src = make();
    src->on_wake(at(0.0));
    EXPECT_FALSE(src->is_open());
    ASSERT_TRUE(src->wake_at().has_value());
    const auto retry = *src->wake_at();
    EXPECT_GT(retry, at(0.0));
    src->on_wake(retry);
    EXPECT_FALSE(src->is_open());
    src->on_wake(*src->wake_at());
    EXPECT_TRUE(src->is_open());
    EXPECT_EQ(sink_.event_kinds(),
              (std::vector<hal::SourceEvent::Kind>{hal::SourceEvent::Kind::Lost, hal::SourceEvent::Kind::Recovered}));
    EXPECT_EQ(test::counter(src->counters(), "open_failures"), 2U);
}

TEST(FtmRegistry, RowValidatesOptionsAndTheRealTransportIsNeverFatal) {
    test::CollectingSink sink;
    const auto bad_key = [&](DriverSpec spec) -> std::string {
        try {
            make_source(spec, sink, nullptr);
        } catch (const DriverOptionError& e) {
            return e.key;
        }
        return "";
    };
    EXPECT_EQ(bad_key({"wifi-ftm", "f", {{"interface", "lo"}}}), "targets");
    EXPECT_EQ(bad_key({"wifi-ftm", "f", {{"targets", "nonsense"}}}), "targets");
    EXPECT_EQ(bad_key({"wifi-ftm", "f", {{"targets", "02:00:00:00:00:01@1"}, {"interval_s", "0"}}}), "interval_s");
    EXPECT_EQ(bad_key({"wifi-ftm", "f", {{"targets", "02:00:00:00:00:01@1"}, {"timeout_s", "x"}}}), "timeout_s");
    EXPECT_EQ(bad_key({"wifi-ftm", "f", {{"targets", "02:00:00:00:00:01@1"}, {"rate", "1"}}}), "rate");
    auto src = make_source({"wifi-ftm", "f", {{"interface", "lo"}, {"targets", "02:00:00:00:00:01@1"},
                                             {"interval_s", "0.5"}}},
                           sink, nullptr);
    ASSERT_NE(src, nullptr);
    EXPECT_EQ(src->name(), "wifi-ftm:lo");
    // This machine has no WiFi: nl80211 is absent or `lo` refuses FTM; either way no throw.
    EXPECT_NO_THROW(src->on_wake(hal::mono_from_ns(1)));
    EXPECT_NO_THROW(src->on_wake(hal::mono_from_ns(2'000'000'000)));
}

}  // namespace
}  // namespace seampos::drivers::wifi
