// The decoders against real captures (../shared/data/captures/wifi, README.md):
// the values the README states, tshark's decoding of the same frames (frame by
// frame), and every prefix of every real beacon dropped and counted.
#include <gtest/gtest.h>

#include <cstdio>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "drivers/wifi/beacon.hpp"
#include "drivers/wifi/monitor_frame.hpp"
#include "drivers/wifi/pcap_file.hpp"
#include "drivers/wifi/radiotap.hpp"
#include "support/shared_data.hpp"

namespace {

using namespace seampos::drivers::wifi;
namespace fs = std::filesystem;

const char* const kFiles[] = {
    "tcpdump_ieee802.11_meshid.pcap",       "tcpdump_ieee802.11_exthdr.pcap",
    "tcpdump_ieee802.11_rx-stbc.pcap",      "scapy_bad_rsn_parsing_overrides_ssid.pcap",
    "radiotap-decoder-java_exemple.pcapng", "radiotap-decoder-java_full_first60s.pcapng",
};

struct Decoded {
    std::vector<PcapRecord> records;
    std::map<std::size_t, seampos::hal::WifiBeacon> beacons;  // by 1-based frame number
    std::vector<std::string> outcome;                         // per frame: the counter it went to
    FrameCounters counters;
    bool truncated_tail = false;
};

std::string outcome_of(const FrameCounters& before, const FrameCounters& after) {
    if (after.beacons != before.beacons) return "beacon";
    if (after.not_beacon != before.not_beacon) return "not_beacon";
    if (after.bad_fcs != before.bad_fcs) return "bad_fcs";
    if (after.truncated != before.truncated) return "truncated";
    return "bad_radiotap";
}

Decoded decode_file(const fs::path& file) {
    Decoded d;
    d.records = read_pcap_file(file, &d.truncated_tail);
    for (std::size_t i = 0; i < d.records.size(); ++i) {
        const auto& r = d.records[i];
        const FrameCounters before = d.counters;
        auto b = decode_monitor_frame(r.data, seampos::hal::mono_from_ns(r.t_ns), "cap", d.counters);
        d.outcome.push_back(outcome_of(before, d.counters));
        if (b) d.beacons.emplace(i + 1, std::move(*b));
    }
    return d;
}

TEST(Captures, ReadmeValues) {
    SEAMPOS_REQUIRE_SHARED(dir, "data/captures/wifi");
    const auto mesh = decode_file(dir / "tcpdump_ieee802.11_meshid.pcap");
    ASSERT_EQ(mesh.records.size(), 3U);
    ASSERT_EQ(mesh.beacons.size(), 1U);
    const auto& b = mesh.beacons.begin()->second;
    EXPECT_EQ(b.tsf_us, 5120001U);
    EXPECT_EQ(b.beacon_interval_tu, 1000);
    EXPECT_EQ(b.freq_mhz, 5745);
    ASSERT_TRUE(b.rx_timestamp);
    EXPECT_EQ(b.rx_timestamp->value, 936891865U);
    EXPECT_EQ(b.rx_timestamp->accuracy, 22);
    EXPECT_EQ(b.rx_timestamp->unit, 1);
    EXPECT_EQ(b.rx_timestamp->sampling_position, 1);
    EXPECT_TRUE(b.rx_timestamp->counter_32bit);
    EXPECT_EQ(b.rx_timestamp->value_ns, 936'891'865'000);
    EXPECT_TRUE(b.rx_tsft_us);
    EXPECT_EQ(mesh.counters.not_beacon, 2U);

    // Its one beacon carries an FCS that does not match (tshark with wlan.check_fcs
    // agrees) and the file ends one byte into a second record header.
    const auto rsn = decode_file(dir / "scapy_bad_rsn_parsing_overrides_ssid.pcap");
    ASSERT_EQ(rsn.records.size(), 1U);
    EXPECT_TRUE(rsn.truncated_tail);
    EXPECT_TRUE(rsn.beacons.empty());
    EXPECT_EQ(rsn.counters.bad_fcs, 1U);
    const auto rt = decode_radiotap(rsn.records[0].data);
    ASSERT_TRUE(rt.ok());
    EXPECT_EQ(rt.header.channel_freq_mhz, 2412);
    const auto mpdu = std::span<const std::uint8_t>(rsn.records[0].data).subspan(rt.header.length);
    const auto rsn_beacon = decode_beacon(mpdu.first(mpdu.size() - 4));
    ASSERT_TRUE(rsn_beacon.ok());
    EXPECT_EQ(rsn_beacon.beacon.ssid, "ROUTE-821E295");
    EXPECT_EQ(rsn_beacon.beacon.tsf_us, 144793985U);
    EXPECT_EQ(rsn_beacon.beacon.beacon_interval_tu, 100);

    const auto java = decode_file(dir / "radiotap-decoder-java_exemple.pcapng");
    ASSERT_EQ(java.beacons.size(), 1U);
    EXPECT_EQ(java.beacons.begin()->second.ssid, "FreeWifi");
    EXPECT_EQ(java.beacons.begin()->second.freq_mhz, 2467);
    EXPECT_FALSE(java.beacons.begin()->second.rx_tsft_us);  // no TSFT in that header

    const auto full = decode_file(dir / "radiotap-decoder-java_full_first60s.pcapng");
    EXPECT_EQ(full.records.size(), 3220U);
    EXPECT_EQ(full.beacons.size(), 2882U);
    std::map<seampos::hal::MacAddress, int> bssids;
    for (const auto& [n, beacon] : full.beacons) ++bssids[beacon.bssid];
    EXPECT_EQ(bssids.size(), 7U);
}

TEST(Captures, NonBeaconFilesGiveNoBeacons) {
    SEAMPOS_REQUIRE_SHARED(dir, "data/captures/wifi");
    for (const char* name : {"tcpdump_ieee802.11_exthdr.pcap", "tcpdump_ieee802.11_rx-stbc.pcap"}) {
        const auto d = decode_file(dir / name);
        EXPECT_EQ(d.counters.frames, d.records.size()) << name;
        EXPECT_EQ(d.counters.beacons, 0U) << name;
        // Every header (extended bitmaps, MCS) decodes; frames end as other types or bad FCS.
        EXPECT_EQ(d.counters.bad_radiotap, 0U) << name;
        EXPECT_EQ(d.counters.truncated, 0U) << name;
        EXPECT_EQ(d.counters.not_beacon + d.counters.bad_fcs, d.records.size()) << name;
    }
    EXPECT_EQ(decode_file(dir / "tcpdump_ieee802.11_exthdr.pcap").records.size(), 26U);
}

bool have_tshark() { return fs::exists(SEAMPOS_TSHARK); }

// tshark's rows: one per frame, '|'-separated fields, the first occurrence of repeated ones.
std::vector<std::vector<std::string>> tshark_rows(const fs::path& file, const std::vector<std::string>& fields) {
    std::string cmd = std::string(SEAMPOS_TSHARK) + " -n -o wlan.check_fcs:TRUE -o wlan.check_checksum:TRUE -r '" +
                      file.string() + "' -T fields -E separator='|' -E occurrence=f";
    for (const auto& f : fields) cmd += " -e " + f;
    cmd += " 2>/dev/null";
    std::unique_ptr<FILE, int (*)(FILE*)> p(popen(cmd.c_str(), "r"), pclose);
    std::vector<std::vector<std::string>> rows;
    if (!p) return rows;
    std::string line;
    for (int c = std::fgetc(p.get()); c != EOF; c = std::fgetc(p.get())) {
        if (c != '\n') {
            line += static_cast<char>(c);
            continue;
        }
        std::vector<std::string> cols(1);
        for (char ch : line) {
            if (ch == '|') cols.emplace_back();
            else cols.back() += ch;
        }
        rows.push_back(std::move(cols));
        line.clear();
    }
    return rows;
}

std::string hex(const std::string& s) {
    std::string out;
    for (unsigned char c : s) {
        char buf[3];
        std::snprintf(buf, sizeof buf, "%02x", c);
        out += buf;
    }
    return out;
}

std::string mac_text(const seampos::hal::MacAddress& m) { return seampos::hal::to_string(m); }

template <class T>
std::string opt_text(const std::optional<T>& v) {
    return v ? std::to_string(*v) : std::string();
}

// Our decoding of one beacon, in tshark's field spelling.
std::vector<std::string> our_row(const seampos::hal::WifiBeacon& b) {
    char cap[8];
    std::snprintf(cap, sizeof cap, "0x%04x", b.capability);
    const std::string ssid = b.ssid.empty() ? "<MISSING>" : hex(b.ssid);
    std::string rate;
    if (b.rate_mbps) {
        char buf[16];
        std::snprintf(buf, sizeof buf, "%g", *b.rate_mbps);
        rate = buf;
    }
    return {"0x0008", std::to_string(b.tsf_us), std::to_string(b.beacon_interval_tu), ssid,
            opt_text(b.signal_dbm), opt_text(b.freq_mhz), opt_text(b.rx_tsft_us), mac_text(b.bssid),
            std::to_string(b.sequence), cap, opt_text(b.ds_channel), rate};
}

// tshark's verdict on one frame: its FCS check first (status 0 = bad), then its
// type. tshark also checks an FCS it assumes when radiotap has no FLAGS field;
// only a frame whose FLAGS announce the FCS (0x10) has one to us.
std::string tshark_outcome(const std::vector<std::string>& row) {
    const std::string& fcs_flag = row[row.size() - 2];
    if (row.back() == "0" && (fcs_flag == "1" || fcs_flag == "True")) return "bad_fcs";
    return row[1] == "0x0008" ? "beacon" : "not_beacon";
}

TEST(Captures, EveryBeaconEqualsTsharkFrameByFrame) {
    SEAMPOS_REQUIRE_SHARED(dir, "data/captures/wifi");
    if (!have_tshark()) {
        if (seampos::test::running_in_ci()) FAIL() << "tshark missing under CI";
        GTEST_SKIP() << "tshark not found (apt install tshark): the cross-check did not run";
    }
    const std::vector<std::string> fields = {
        "frame.number", "wlan.fc.type_subtype", "wlan.fixed.timestamp", "wlan.fixed.beacon", "wlan.ssid",
        "radiotap.dbm_antsignal", "radiotap.channel.freq", "radiotap.mactime", "wlan.bssid", "wlan.seq",
        "wlan.fixed.capabilities", "wlan.ds.current_channel", "radiotap.datarate", "radiotap.flags.fcs", "wlan.fcs.status"};
    std::size_t compared = 0;
    std::size_t frames = 0;
    for (const char* name : kFiles) {
        const auto d = decode_file(dir / name);
        const auto rows = tshark_rows(dir / name, fields);
        ASSERT_EQ(rows.size(), d.records.size()) << name;
        for (const auto& row : rows) {
            ASSERT_EQ(row.size(), fields.size()) << name;
            const std::size_t number = std::stoul(row[0]);
            ASSERT_LE(number, d.outcome.size()) << name;
            EXPECT_EQ(d.outcome[number - 1], tshark_outcome(row)) << name << " frame " << number;
            ++frames;
            const auto it = d.beacons.find(number);
            if (it == d.beacons.end()) continue;
            const std::vector<std::string> want(row.begin() + 1, row.end() - 2);
            EXPECT_EQ(our_row(it->second), want) << name << " frame " << number;
            ++compared;
        }
    }
    EXPECT_EQ(frames, 3254U);
    EXPECT_EQ(compared, 2884U);  // every beacon with a good FCS: 1 + 2882 + 1 (+ 0 of the bad-FCS one)
}

TEST(Captures, EveryPrefixOfEveryRealBeaconIsDropped) {
    SEAMPOS_REQUIRE_SHARED(dir, "data/captures/wifi");
    std::size_t prefixes = 0;
    for (const char* name : {"tcpdump_ieee802.11_meshid.pcap", "radiotap-decoder-java_exemple.pcapng",
                             "radiotap-decoder-java_full_first60s.pcapng"}) {
        const auto d = decode_file(dir / name);
        ASSERT_FALSE(d.beacons.empty()) << name;
        const auto& frame = d.records.at(d.beacons.begin()->first - 1).data;
        FrameCounters c;
        for (std::size_t n = 0; n < frame.size(); ++n) {
            const std::span<const std::uint8_t> prefix(frame.data(), n);
            EXPECT_FALSE(decode_monitor_frame(prefix, {}, "cap", c)) << name << " prefix " << n;
        }
        EXPECT_EQ(c.frames, frame.size());
        EXPECT_EQ(c.bad_radiotap + c.truncated + c.bad_fcs + c.not_beacon, frame.size()) << name;
        prefixes += frame.size();
    }
    EXPECT_GT(prefixes, 300U);
}

TEST(Captures, PcapReaderRefusesOtherFiles) {
    const fs::path bogus = fs::temp_directory_path() / "seampos-wifi-not-a-pcap.pcap";
    {
        std::FILE* f = std::fopen(bogus.c_str(), "wb");
        ASSERT_NE(f, nullptr);
        std::fputs("not a capture file\n", f);
        std::fclose(f);
    }
    EXPECT_THROW(read_pcap_file(bogus), PcapError);
    fs::remove(bogus);
    EXPECT_THROW(read_pcap_file("/nonexistent/wifi.pcap"), PcapError);
}

}  // namespace
