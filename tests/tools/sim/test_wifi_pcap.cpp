// wifi.pcap as standard tools see it: tshark decodes every record the simulator
// wrote, and each decoded field equals what the simulator meant to write.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "support/shared_data.hpp"
#include "drivers/common/pcap_writer.hpp"
#include "hal/units.hpp"
#include "tools/sim/wifi_sim.hpp"
#include "tools/sim/world.hpp"

namespace seampos::sim {
namespace {

namespace fs = std::filesystem;

fs::path temp_dir(const std::string& name) {
    const fs::path d = fs::temp_directory_path() / ("seampos-test-wifi-" + name + "-" + std::to_string(::getpid()));
    fs::remove_all(d);
    fs::create_directories(d);
    return d;
}

bool have_tshark() { return fs::exists(SEAMPOS_TSHARK); }

#define REQUIRE_TSHARK()                                                                      \
    if (!have_tshark()) {                                                                     \
        if (::seampos::test::running_in_ci()) FAIL() << "tshark missing under CI";          \
        GTEST_SKIP() << "tshark not found (apt install tshark) - skipping the decode check"; \
    }

std::vector<std::string> split(const std::string& text, char sep) {
    std::vector<std::string> out;
    std::size_t at = 0;
    for (std::size_t next; (next = text.find(sep, at)) != std::string::npos; at = next + 1) out.push_back(text.substr(at, next - at));
    out.push_back(text.substr(at));
    return out;
}

// tshark's field rows for every frame (tab separated).
std::vector<std::vector<std::string>> tshark_fields(const fs::path& file, const std::vector<std::string>& fields,
                                                     const std::string& filter = "") {
    std::string cmd = std::string(SEAMPOS_TSHARK) + " -n -o wlan.check_fcs:TRUE -o wlan.check_checksum:TRUE -r '" + file.string() + "' -T fields";
    if (!filter.empty()) cmd += " -Y '" + filter + "'";
    for (const auto& f : fields) cmd += " -e " + f;
    cmd += " 2>/dev/null";
    std::vector<std::vector<std::string>> rows;
    FILE* p = ::popen(cmd.c_str(), "r");
    if (p == nullptr) return rows;
    std::string all;
    char buf[4096];
    for (std::size_t n; (n = std::fread(buf, 1, sizeof buf, p)) > 0;) all.append(buf, n);
    ::pclose(p);
    for (const std::string& line : split(all, '\n')) {
        if (!line.empty()) rows.push_back(split(line, '\t'));
    }
    return rows;
}

// "1428912000.123456789" -> ns
std::int64_t epoch_ns(const std::string& s) {
    const auto dot = s.find('.');
    std::string frac = dot == std::string::npos ? "" : s.substr(dot + 1);
    frac.resize(9, '0');
    return std::stoll(s.substr(0, dot)) * 1'000'000'000 + std::stoll(frac);
}

std::string hex_ssid(const std::string& ssid) {  // tshark 4.0 prints the FT_BYTES SSID as hex
    std::string out;
    char b[3];
    for (const char c : ssid) {
        std::snprintf(b, sizeof b, "%02x", static_cast<unsigned char>(c));
        out += b;
    }
    return out;
}

std::string bytes_of(const fs::path& f) {
    std::string out(fs::file_size(f), '\0');
    FILE* in = std::fopen(f.c_str(), "rb");
    if (in == nullptr) return {};
    out.resize(std::fread(out.data(), 1, out.size(), in));
    std::fclose(in);
    return out;
}


Scenario four_ap_scenario() {
    Scenario s;
    s.name = "wifi-test";
    s.duration_s = 3.0;
    s.wifi.enabled = true;
    s.wifi.clock_noise.scale = 1e-6;
    const double corners[4][2] = {{-40, -40}, {40, -40}, {40, 40}, {-40, 40}};
    for (int i = 0; i < 4; ++i) {
        ApSpec ap;
        ap.bssid = "02:5E:A0:00:01:0" + std::to_string(i + 1);
        ap.ssid = "seampos-ap" + std::to_string(i + 1);
        ap.position_m = {corners[i][0], corners[i][1], 3.0};
        ap.clock_offset_ppm = 3.0 * (i + 1);
        ap.channel = i == 3 ? 36 : 1 + 5 * i;
        s.aps.push_back(ap);
    }
    DeviceSpec walker;
    walker.id = "dev0";
    walker.motion.kind = Motion::Kind::Waypoints;
    walker.motion.waypoints_m = {{-10, 0}, {10, 0}};
    walker.motion.speed_mps = 1.0;
    s.devices.push_back(walker);
    DeviceSpec far;
    far.id = "dev1";
    far.motion.kind = Motion::Kind::Static;
    far.motion.waypoints_m = {{20000, 0}};  // 20 km: hears nothing (free space > 125 dB)
    s.devices.push_back(far);
    return s;
}

std::uint64_t le(const std::string& b, std::size_t at, int n) {
    std::uint64_t v = 0;
    for (int i = 0; i < n; ++i) v |= static_cast<std::uint64_t>(static_cast<unsigned char>(b.at(at + static_cast<std::size_t>(i)))) << (8 * i);
    return v;
}

TEST(WifiPcap, LibpcapFileHasNanosecondMagicAndRadiotapLinkType) {
    const fs::path d = temp_dir("magic");
    drivers::PcapFileWriter w(d / "x.pcap", drivers::kLinktypeRadiotap);
    const std::vector<std::uint8_t> frame = encode_frame(RadiotapFields{}, BeaconFields{});
    w.write(12'345'678'901'234'567, frame);
    const auto size = w.close();
    const std::string b = bytes_of(d / "x.pcap");
    ASSERT_EQ(b.size(), size);
    ASSERT_EQ(b.size(), 24U + 16U + frame.size());
    EXPECT_EQ(le(b, 0, 4), 0xA1B23C4DU);
    EXPECT_EQ(le(b, 16, 4), 65535U);  // snaplen
    EXPECT_EQ(le(b, 20, 4), 127U);    // LINKTYPE_IEEE802_11_RADIOTAP
    EXPECT_EQ(le(b, 24, 4), 12'345'678U);
    EXPECT_EQ(le(b, 28, 4), 901'234'567U);
    EXPECT_EQ(le(b, 32, 4), frame.size());
    EXPECT_EQ(b.substr(40), std::string(frame.begin(), frame.end()));
    fs::remove_all(d);
}

struct Sim {
    World world;
    WifiSimulator wifi;
    Sim(const Scenario& s, ErrorModel m, std::uint64_t seed = 7) : world(s, seed), wifi(world, m) {}
};

TEST(WifiSim, TsharkDecodesEveryBeaconWithTheFieldsWeWrote) {
    REQUIRE_TSHARK();
    const fs::path d = temp_dir("decode");
    Sim sim(four_ap_scenario(), ErrorModel::Thesis);
    const auto written = sim.wifi.write_device(0, d);
    const auto rx = sim.wifi.receive(0);
    ASSERT_EQ(written.size(), 1U);
    EXPECT_EQ(written[0].stream, "wifi.pcap");
    ASSERT_GT(rx.size(), 40U);  // 4 APs x ~29 beacons in 3 s, all in range
    EXPECT_EQ(written[0].records, rx.size());
    EXPECT_EQ(written[0].bytes, fs::file_size(d / "wifi.pcap"));
    const fs::path f = d / "wifi.pcap";
    EXPECT_EQ(tshark_fields(f, {"frame.number"}, "wlan.fc.type_subtype == 8").size(), rx.size());
    const auto rows = tshark_fields(f, {"frame.time_epoch", "wlan.fixed.timestamp", "wlan.ssid", "radiotap.dbm_antsignal",
                                        "radiotap.channel.freq", "radiotap.mactime", "radiotap.timestamp.ts",
                                        "radiotap.timestamp.accuracy", "wlan.bssid", "wlan.seq", "wlan.fcs.status",
                                        "wlan.fixed.beacon", "wlan.tag.oui"});
    ASSERT_EQ(rows.size(), rx.size());
    for (std::size_t i = 0; i < rx.size(); ++i) {
        const auto& r = rows[i];
        ASSERT_EQ(r.size(), 13U) << i;
        const BeaconFields b = sim.wifi.beacon_fields(rx[i].ap, rx[i].beacon);
        const SimAp& ap = sim.wifi.aps()[rx[i].ap];
        EXPECT_EQ(epoch_ns(r[0]), rx[i].pcap_ns) << i;
        EXPECT_EQ(std::stoull(r[1]), b.tsf_us) << i;
        EXPECT_EQ(r[2], hex_ssid(ap.spec.ssid)) << i;
        EXPECT_EQ(std::stoi(r[3]), rx[i].radiotap.dbm_antsignal) << i;
        EXPECT_EQ(std::stoi(r[4]), ap.freq_mhz) << i;
        EXPECT_EQ(std::stoull(r[5]), rx[i].radiotap.tsft_us) << i;
        EXPECT_EQ(std::stoull(r[6]), rx[i].radiotap.timestamp) << i;
        EXPECT_EQ(std::stoul(r[7]), rx[i].radiotap.timestamp_accuracy) << i;
        EXPECT_EQ(r[8], "02:5e:a0:00:01:0" + std::to_string(rx[i].ap + 1)) << i;
        EXPECT_EQ(std::stoul(r[9]), b.sequence) << i;
        EXPECT_EQ(r[10], "1") << i;  // FCS good
        EXPECT_EQ(std::stoul(r[11]), 100U) << i;
        EXPECT_EQ(std::stoul(r[12]), 0x5A5EA0U) << r[12];  // the vendor IE's OUI
        if (i > 0) {
            EXPECT_GE(rx[i].pcap_ns, rx[i - 1].pcap_ns);
        }
    }
    fs::remove_all(d);
}

TEST(WifiSim, ReceiveTimesAreGeometryPlusTheConfiguredTimeError) {
    for (const char* reference : {"gnss", "network"}) {
        Scenario s = four_ap_scenario();
        s.duration_s = 10.0;
        s.wifi.time_reference = reference;
        Sim sim(s, ErrorModel::Thesis);
        const double sigma = s.wifi.time_reference == "gnss" ? s.wifi.gnss_time_sigma_ns : s.wifi.network_time_sigma_ns;
        double sum2 = 0.0;
        const auto rx = sim.wifi.receive(0);
        ASSERT_GT(rx.size(), 300U);
        for (const BeaconRx& r : rx) {
            const SimAp& ap = sim.wifi.aps()[r.ap];
            const BeaconTx& tx = ap.beacons[r.beacon];
            const auto b = sim.wifi.beacon_fields(r.ap, r.beacon);
            ASSERT_EQ(b.tx_time_ns, ap.clock.read_ns(tx.t_tx_ns));
            EXPECT_EQ(b.tsf_us, static_cast<std::uint64_t>(*b.tx_time_ns / 1000));
            const double range_m = (ap.spec.position_m - sim.world.state(0, tx.t_tx_ns).position_m).norm();
            const double t_rx = static_cast<double>(tx.t_tx_ns) + range_m / (hal::kSpeedOfLightMps * 1e-9);
            const double err = static_cast<double>(static_cast<std::int64_t>(r.radiotap.timestamp) - sim.world.utc_ns(0)) - t_rx;
            sum2 += err * err;
        }
        const double rms = std::sqrt(sum2 / static_cast<double>(rx.size()));
        // > 300 samples: the RMS estimate is within ~8% (2 sigma) of sigma; 20% is a safe bound.
        EXPECT_NEAR(rms / sigma, 1.0, 0.2) << reference << " rms " << rms;
    }
}

TEST(WifiSim, BeaconsFollowTheApClockTbttAndHearingFollowsPathLoss) {
    Sim sim(four_ap_scenario(), ErrorModel::Thesis);
    for (const SimAp& ap : sim.wifi.aps()) {
        ASSERT_GT(ap.beacons.size(), 25U);
        for (std::size_t k = 1; k < ap.beacons.size(); ++k) {
            const std::int64_t d_ns = ap.beacons[k].ap_tx_ns - ap.beacons[k - 1].ap_tx_ns;
            // One beacon interval (102.4 ms) in the AP's clock, +- the DCF access delay (50-670 us).
            EXPECT_NEAR(static_cast<double>(d_ns), 102'400'000.0, 621'000.0);
            EXPECT_EQ(ap.beacons[k].sequence, (ap.beacons[k - 1].sequence + 1) & 0x0FFF);
            const std::int64_t since_tbtt = ap.beacons[k].ap_tx_ns % 102'400'000;
            EXPECT_GE(since_tbtt, 49'000);
            EXPECT_LE(since_tbtt, 671'000);
        }
    }
    EXPECT_TRUE(sim.wifi.receive(1).empty());  // 20 km away
    const fs::path d = temp_dir("far");
    const auto w = sim.wifi.write_device(1, d);
    ASSERT_EQ(w.size(), 1U);
    EXPECT_EQ(w[0].records, 0U);
    EXPECT_EQ(w[0].bytes, 24U);  // the pcap file header alone
    fs::remove_all(d);
}

TEST(WifiSim, SameSeedSameBytesOtherSeedOtherBytesAndApsCsv) {
    const fs::path a = temp_dir("det-a");
    const fs::path b = temp_dir("det-b");
    const fs::path c = temp_dir("det-c");
    {
        Sim s1(four_ap_scenario(), ErrorModel::Thesis, 11);
        Sim s2(four_ap_scenario(), ErrorModel::Thesis, 11);
        Sim s3(four_ap_scenario(), ErrorModel::Thesis, 12);
        s1.wifi.write_device(0, a);
        s2.wifi.write_device(0, b);
        s3.wifi.write_device(0, c);
        s1.wifi.write_aps_csv(a / "aps.csv");
        s2.wifi.write_aps_csv(b / "aps.csv");
        const auto st = s3.wifi.write_aps_csv(c / "aps.csv");
        EXPECT_EQ(st.records, 4U);
        const auto lines = split(bytes_of(c / "aps.csv"), '\n');
        ASSERT_EQ(lines.size(), 6U);  // header, 4 rows, the empty rest after the last LF
        EXPECT_EQ(lines[0], "bssid,ssid,east_m,north_m,up_m,channel,freq_mhz,tx_power_dbm,beacon_interval_tu,clock_offset_ppm,tsf_start_us");
        EXPECT_EQ(lines[1], "02:5E:A0:00:01:01,seampos-ap1,-40.000,-40.000,3.000,1,2412,20.0,100,3," +
                            std::to_string(s3.wifi.aps()[0].tsf_start_us));
    }
    EXPECT_EQ(bytes_of(a / "wifi.pcap"), bytes_of(b / "wifi.pcap"));
    EXPECT_EQ(bytes_of(a / "aps.csv"), bytes_of(b / "aps.csv"));
    EXPECT_NE(bytes_of(a / "wifi.pcap"), bytes_of(c / "wifi.pcap"));
    for (const auto& d : {a, b, c}) fs::remove_all(d);
}

TEST(WifiSim, RealisticModelHasNoVendorIeAndMicrosecondTimestamps) {
    REQUIRE_TSHARK();
    const fs::path d = temp_dir("realistic");
    Sim sim(four_ap_scenario(), ErrorModel::Realistic);
    sim.wifi.write_device(0, d);
    const auto rx = sim.wifi.receive(0);
    ASSERT_FALSE(rx.empty());
    EXPECT_TRUE(tshark_fields(d / "wifi.pcap", {"frame.number"}, "wlan.tag.number == 221").empty());
    const auto rows = tshark_fields(d / "wifi.pcap", {"radiotap.timestamp.unit", "radiotap.timestamp.accuracy",
                                                      "radiotap.channel.freq"});
    ASSERT_EQ(rows.size(), rx.size());
    for (const auto& r : rows) {
        EXPECT_EQ(r[0], "1");  // microseconds
        EXPECT_EQ(r[1], r[2] == "5180" ? "8" : "22");
    }
    fs::remove_all(d);
}

}  // namespace
}  // namespace seampos::sim
