// The simulator's FTM ranges (docs/sim-wifi.md "FTM"): ftm.pcap decodes in
// tshark as nl80211 peer-measurement results, replays through ReplaySource into
// the ranges the simulator meant, and the statistics of (range - true) match the
// configured bias, noise and NLOS model.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include "drivers/replay/replay_source.hpp"
#include "drivers/wifi/nl80211_pcap.hpp"
#include "tests/drivers/replay/support.hpp"
#include "support/shared_data.hpp"
#include "tools/sim/scenario_parse.hpp"
#include "tools/sim/wifi_ftm.hpp"
#include "tools/sim/wifi_sim.hpp"
#include "tools/sim/world.hpp"

namespace seampos::sim {
namespace {

namespace fs = std::filesystem;

// A static device among four FTM APs (one not a responder), no walls: LOS only.
Scenario ftm_scenario(double duration_s) {
    Scenario s;
    s.name = "ftm-test";
    s.duration_s = duration_s;
    s.wifi.enabled = true;
    s.wifi.ftm = true;
    s.wifi.clock_noise.scale = 1e-6;
    const double corners[4][2] = {{-20, -15}, {25, -10}, {20, 30}, {-15, 20}};
    for (int i = 0; i < 4; ++i) {
        ApSpec ap;
        ap.bssid = "02:5E:A0:00:01:0" + std::to_string(i + 1);
        ap.ssid = "ap" + std::to_string(i + 1);
        ap.position_m = {corners[i][0], corners[i][1], 3.0};
        ap.channel = i == 3 ? 36 : 1 + 5 * i;
        ap.ftm_responder = i != 2;
        s.aps.push_back(ap);
    }
    DeviceSpec d;
    d.id = "dev0";
    d.motion.kind = Motion::Kind::Static;
    d.motion.waypoints_m = {{1, 2}};
    s.devices.push_back(d);
    return s;
}

struct Sample {
    double mean = 0.0;
    double sd = 0.0;
    std::size_t n = 0;
};
Sample stats(const std::vector<double>& v) {
    Sample s;
    s.n = v.size();
    for (double x : v) s.mean += x;
    s.mean /= static_cast<double>(s.n);
    for (double x : v) s.sd += (x - s.mean) * (x - s.mean);
    s.sd = std::sqrt(s.sd / static_cast<double>(s.n - 1));
    return s;
}

// Writes device 0's files and a manifest naming ftm.pcap, as `seampos sim` does.
fs::path write_recording(const test::TempDir& dir, const World& world) {
    WifiSimulator wifi(world, ErrorModel::Realistic);
    fs::create_directories(dir / "dev0");
    const auto written = wifi.write_device(0, dir / "dev0");
    std::string streams;
    for (const auto& w : written) streams += (streams.empty() ? "\"" : ",\"") + w.stream + "\"";
    test::write_file(dir / "recording.json", R"({"format":"seampos-recording","version":1,"devices":[{"id":"dev0","streams":[)" +
                                                 streams + "]}]}");
    return dir / "dev0" / "ftm.pcap";
}

std::vector<hal::WifiRange> replay_ranges(const fs::path& dir, hal::Counters* counters = nullptr) {
    test::CollectingSink sink;
    drivers::replay::ReplaySource src(dir, {.rate = 1.0, .fast = true, .device = "", .max_records_per_wake = 1000}, sink);
    src.start(hal::mono_from_ns(0));
    while (!src.finished()) src.on_wake(hal::mono_from_ns(0));
    if (counters != nullptr) *counters = src.counters();
    return sink.of<hal::WifiRange>();
}

TEST(WifiFtm, ReplayReturnsTheRangesTheSimulatorWrote) {
    const World world(ftm_scenario(20.0), 7);
    test::TempDir dir;
    write_recording(dir, world);
    hal::Counters counters;
    const auto got = replay_ranges(dir.path(), &counters);
    const WifiSimulator wifi(world, ErrorModel::Realistic);  // owns the APs FtmSimulator refers to
    const FtmSimulator ftm(world, wifi.aps());
    const auto want = ftm.ranges(0);
    ASSERT_GT(want.size(), 40U);  // 3 responders x ~20 sessions
    ASSERT_EQ(got.size(), want.size());
    const auto& aps = world.scenario().aps;
    for (std::size_t i = 0; i < want.size(); ++i) {
        EXPECT_EQ(hal::to_ns(got[i].t), want[i].pcap_ns) << i;
        EXPECT_EQ(got[i].bssid, parse_mac(aps[want[i].ap].bssid)) << i;
        EXPECT_NEAR(got[i].range_m, want[i].reported_range_m, 1e-9) << i;
        EXPECT_EQ(got[i].rtt_ps, want[i].rtt_ps) << i;
        EXPECT_NEAR(got[i].range_var_m2, 0.04, 1e-4) << i;  // sigma 0.2 m as rtt_variance
        EXPECT_EQ(got[i].bursts_attempted, kFtmFramesPerBurst);
        EXPECT_NE(want[i].ap, 2U) << "AP 3 is not an FTM responder";
    }
    EXPECT_TRUE(std::is_sorted(got.begin(), got.end(), [](auto& a, auto& b) { return a.t < b.t; }));
    EXPECT_EQ(test::counter(counters, "ftm_ranges"), want.size());
    EXPECT_EQ(test::counter(counters, "ftm_records"), want.size() + 1);  // + the family record
    EXPECT_EQ(test::counter(counters, "ftm_bad_records"), 0U);
}

TEST(WifiFtm, ErrorStatisticsMatchTheConfiguredBiasAndSigma) {
    const World world(ftm_scenario(400.0), 11);
    test::TempDir dir;
    write_recording(dir, world);
    const auto got = replay_ranges(dir.path());
    const WifiSimulator wifi(world, ErrorModel::Realistic);  // owns the APs FtmSimulator refers to
    const FtmSimulator ftm(world, wifi.aps());
    const auto truth = ftm.ranges(0);
    ASSERT_EQ(got.size(), truth.size());
    std::map<std::size_t, std::vector<double>> err;  // per AP: replayed range - true range
    for (std::size_t i = 0; i < got.size(); ++i) err[truth[i].ap].push_back(got[i].range_m - truth[i].true_range_m);
    ASSERT_EQ(err.size(), 3U);
    const double sigma = world.scenario().wifi.ftm_sigma_m;
    for (const auto& [ap, e] : err) {
        const Sample s = stats(e);
        const double bias = ftm.bias_m(0, ap);
        EXPECT_GE(bias, 1.8);
        EXPECT_LE(bias, 2.4);
        ASSERT_GT(s.n, 300U);
        // 4.5 standard errors: a correct model fails this about once in 1e5 runs.
        EXPECT_NEAR(s.mean, bias, 4.5 * sigma / std::sqrt(static_cast<double>(s.n))) << "AP " << ap;
        EXPECT_NEAR(s.sd, sigma, 4.5 * sigma / std::sqrt(2.0 * static_cast<double>(s.n))) << "AP " << ap;
        std::printf("AP %zu: n %zu, bias %.4f m, mean(range - true) %.4f m, sd %.4f m\n", ap, s.n, bias, s.mean, s.sd);
    }
}

TEST(WifiFtm, EachWallAddsAPositiveExcess) {
    Scenario s = ftm_scenario(300.0);
    s.walls.push_back(Wall{{-40, -5}, {0, -5}, "thick"});  // between the device and AP 1 only
    s.wifi.sensitivity_dbm = -110.0;                          // heard through the wall every session
    const World world(s, 5);
    const WifiSimulator wifi(world, ErrorModel::Realistic);  // owns the APs FtmSimulator refers to
    const FtmSimulator ftm(world, wifi.aps());
    std::map<std::size_t, std::vector<double>> nlos;
    for (const FtmRx& r : ftm.ranges(0)) {
        EXPECT_GE(r.nlos_m, 0.0);
        EXPECT_NEAR(r.reported_range_m, r.true_range_m + r.bias_m + r.nlos_m + r.noise_m, 1e-3);
        nlos[r.ap].push_back(r.nlos_m);
    }
    for (double x : nlos.at(1)) EXPECT_EQ(x, 0.0);  // AP 2 is in sight
    ASSERT_GT(nlos.at(0).size(), 200U);
    const Sample thick = stats(nlos.at(0));
    // Exponential of mean 0.8 m: its sd equals its mean.
    EXPECT_NEAR(thick.mean, s.wifi.ftm_nlos_thick_m, 4.5 * s.wifi.ftm_nlos_thick_m / std::sqrt(static_cast<double>(thick.n)));
}

TEST(WifiFtm, SameSeedSameBytesAndOffByDefault) {
    const World a(ftm_scenario(5.0), 3);
    test::TempDir d1;
    test::TempDir d2;
    const std::string b1 = test::read_file(write_recording(d1, a));
    const std::string b2 = test::read_file(write_recording(d2, a));
    EXPECT_EQ(b1, b2);
    const World other(ftm_scenario(5.0), 4);
    test::TempDir d3;
    EXPECT_NE(test::read_file(write_recording(d3, other)), b1);

    const Scenario parsed = parse_scenario(
        "[wifi]\n[[ap]]\nposition = [0, 0, 3]\n[[device]]\nid = \"x\"\nposition = [1, 1]\n", "t.toml");
    EXPECT_FALSE(parsed.wifi.ftm);
    EXPECT_TRUE(parsed.aps.at(0).ftm_responder);
    EXPECT_DOUBLE_EQ(parsed.wifi.ftm_interval_s, 1.0);
    const World off(parsed, 1);
    test::TempDir d4;
    fs::create_directories(d4 / "x");
    for (const auto& w : WifiSimulator(off, ErrorModel::Realistic).write_device(0, d4 / "x")) EXPECT_NE(w.stream, "ftm.pcap");
    EXPECT_FALSE(fs::exists(d4 / "x" / "ftm.pcap"));
}

TEST(WifiFtm, ScenarioKeysAreParsedAndChecked) {
    const Scenario s = parse_scenario(
        "[wifi]\nftm = true\nftm_interval_s = 0.5\nftm_sigma_m = 0.3\n"
        "[[ap]]\nposition = [0, 0, 3]\nftm_responder = false\n[[device]]\nid = \"x\"\nposition = [1, 1]\n",
        "t.toml");
    EXPECT_TRUE(s.wifi.ftm);
    EXPECT_DOUBLE_EQ(s.wifi.ftm_interval_s, 0.5);
    EXPECT_DOUBLE_EQ(s.wifi.ftm_sigma_m, 0.3);
    EXPECT_FALSE(s.aps.at(0).ftm_responder);
    EXPECT_THROW(parse_scenario("[wifi]\nftm_bias_min_m = 3\nftm_bias_max_m = 2\n", "t.toml"), ScenarioError);
    EXPECT_THROW(parse_scenario("[wifi]\nftm_interval_s = 0\n", "t.toml"), ScenarioError);
}

// ---- tshark ----

std::string run(const std::string& cmd) {
    std::string out;
    FILE* p = ::popen(cmd.c_str(), "r");
    if (p == nullptr) return out;
    char buf[4096];
    for (std::size_t n; (n = std::fread(buf, 1, sizeof buf, p)) > 0;) out.append(buf, n);
    ::pclose(p);
    return out;
}

std::size_t count_of(const std::string& text, const std::string& what) {
    std::size_t n = 0;
    for (auto at = text.find(what); at != std::string::npos; at = text.find(what, at + what.size())) ++n;
    return n;
}

TEST(WifiFtm, TsharkDecodesTheResultsAsNl80211) {
    if (!fs::exists(SEAMPOS_TSHARK)) {
        if (test::running_in_ci()) FAIL() << "tshark missing under CI";
        GTEST_SKIP() << "tshark not found";
    }
    const World world(ftm_scenario(10.0), 9);
    test::TempDir dir;
    const fs::path file = write_recording(dir, world);
    const WifiSimulator wifi(world, ErrorModel::Realistic);
    const auto want = FtmSimulator(world, wifi.aps()).ranges(0);
    ASSERT_FALSE(want.empty());
    const std::string tshark = std::string(SEAMPOS_TSHARK) + " -n -r '" + file.string() + "'";
    // Message counts: one controller NEWFAMILY, then one nl80211 result per range.
    const std::string cmds = run(tshark + " -T fields -e genl.cmd 2>/dev/null");
    EXPECT_EQ(count_of(cmds, "\n"), want.size() + 1);
    const std::string verbose = run(tshark + " -V 2>/dev/null");
    EXPECT_EQ(count_of(verbose, "Linux 802.11 Netlink"), want.size());
    EXPECT_EQ(count_of(verbose, "NL80211_CMD_PEER_MEASUREMENT_RESULT"), want.size());
    // One attribute cross-checked: the first result's cookie (NL80211_ATTR_COOKIE, u64).
    const std::string first = run(tshark + " -V -Y 'frame.number == 2' 2>/dev/null");
    EXPECT_NE(first.find("NL80211_ATTR_COOKIE"), std::string::npos) << first;
    char cookie[64];
    std::snprintf(cookie, sizeof cookie, "Attribute Value: 0x%016llx (%llu)", static_cast<unsigned long long>(want[0].cookie),
                  static_cast<unsigned long long>(want[0].cookie));
    const auto at = first.find("NL80211_ATTR_COOKIE (88)");
    ASSERT_NE(at, std::string::npos) << first;
    EXPECT_NE(first.find(cookie, at), std::string::npos) << first;
    EXPECT_LT(first.find(cookie, at), first.find("NL80211_ATTR_PEER_MEASUREMENTS", at)) << "the value under COOKIE";
}

}  // namespace
}  // namespace seampos::sim
