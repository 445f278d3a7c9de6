// The recorder's pcap streams: wifi.pcap (radiotap) and ftm.pcap (nlmon cooked
// netlink) written by RecordingWriter, read back by seampos's readers and by
// tshark, and still whole-record files when the writer is killed (SIGKILL).
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <memory>
#include <random>
#include <system_error>
#include <thread>

#include "drivers/replay/recording.hpp"
#include "drivers/wifi/nl80211_pcap.hpp"
#include "drivers/wifi/pcap_file.hpp"
#include "support.hpp"

namespace seampos::drivers::replay {
namespace {

namespace nl = wifi::nl80211;

// A minimal monitor frame: an 8-byte radiotap header (no fields), then a beacon
// from `bssid` with its SSID element.
std::vector<std::uint8_t> beacon_frame(std::uint8_t last_octet, const std::string& ssid) {
    std::vector<std::uint8_t> f{0, 0, 8, 0, 0, 0, 0, 0};            // radiotap v0, len 8, present 0
    const std::array<std::uint8_t, 6> bssid{0x02, 0x11, 0x22, 0x33, 0x44, last_octet};
    f.insert(f.end(), {0x80, 0x00, 0x00, 0x00});                     // frame control: beacon, duration
    f.insert(f.end(), 6, 0xff);                                      // addr1: broadcast
    f.insert(f.end(), bssid.begin(), bssid.end());                   // addr2: SA
    f.insert(f.end(), bssid.begin(), bssid.end());                   // addr3: BSSID
    f.insert(f.end(), {0x10, 0x00});                                 // sequence
    for (int i = 0; i < 8; ++i) f.push_back(static_cast<std::uint8_t>(i + 1));  // TSF
    f.insert(f.end(), {0x64, 0x00, 0x01, 0x04});                     // interval 100 TU, capability
    f.push_back(0);                                                  // SSID element
    f.push_back(static_cast<std::uint8_t>(ssid.size()));
    f.insert(f.end(), ssid.begin(), ssid.end());
    return f;
}

std::span<const char> chars(const std::vector<std::uint8_t>& v) {
    return {reinterpret_cast<const char*>(v.data()), v.size()};
}

std::string run(const std::string& cmd) {
    std::string out;
    std::unique_ptr<FILE, int (*)(FILE*)> p(::popen(cmd.c_str(), "r"), ::pclose);
    if (!p) return out;
    std::array<char, 4096> buf{};
    while (std::fgets(buf.data(), buf.size(), p.get()) != nullptr) out += buf.data();
    return out;
}

bool have_tshark() { return !run("command -v tshark 2>/dev/null").empty(); }

constexpr std::int64_t kT0 = 1234 * hal::kNsPerSecond + 567;  // odd ns: precision is visible

TEST(WriterPcap, WifiPcapReadsBackWithNanosecondTimes) {
    test::TempDir dir;
    const std::vector<std::vector<std::uint8_t>> frames{beacon_frame(1, "alpha"), beacon_frame(2, "beta"),
                                                        beacon_frame(3, "")};
    {
        RecordingWriter w(dir / "rec");
        for (std::size_t i = 0; i < frames.size(); ++i) {
            w.on_raw("d0", kWifiPcapStream, hal::mono_from_ns(kT0 + static_cast<std::int64_t>(i) * 102'400'001),
                     chars(frames[i]));
        }
        EXPECT_EQ(w.counters().records, 3u);
        EXPECT_TRUE(w.manifest().find_device("d0")->has_stream("wifi.pcap"));
    }
    const auto file = dir / "rec/d0/wifi.pcap";
    const std::string bytes = test::read_file(file);
    std::uint32_t magic = 0;
    std::uint32_t linktype = 0;
    ASSERT_GE(bytes.size(), kPcapFileHeaderBytes);
    std::memcpy(&magic, bytes.data(), 4);
    std::memcpy(&linktype, bytes.data() + 20, 4);
    EXPECT_EQ(magic, 0xa1b23c4du);
    EXPECT_EQ(linktype, 127u);
    wifi::PcapReader reader(file);
    EXPECT_TRUE(reader.nanosecond_file());
    for (std::size_t i = 0; i < frames.size(); ++i) {
        const auto rec = reader.next();
        ASSERT_TRUE(rec) << i;
        EXPECT_EQ(rec->t_ns, kT0 + static_cast<std::int64_t>(i) * 102'400'001);
        EXPECT_EQ(rec->original_length, frames[i].size());
        EXPECT_TRUE(std::equal(rec->data.begin(), rec->data.end(), frames[i].begin(), frames[i].end()));
    }
    EXPECT_FALSE(reader.next());
}

TEST(WriterPcap, TsharkDecodesTheRecordedBeacons) {
    if (!have_tshark()) GTEST_SKIP() << "tshark not installed (scripts/install-deps.sh installs it)";
    test::TempDir dir;
    {
        RecordingWriter w(dir / "rec");
        w.on_raw("d0", kWifiPcapStream, hal::mono_from_ns(kT0), chars(beacon_frame(0xa1, "alpha")));
        w.on_raw("d0", kWifiPcapStream, hal::mono_from_ns(kT0 + 1), chars(beacon_frame(0xb2, "beta")));
    }
    const auto out = run("tshark -r '" + (dir / "rec/d0/wifi.pcap").string() +
                         "' -T fields -E separator=, -e frame.time_epoch -e wlan.fc.type_subtype "
                         "-e wlan.bssid -e wlan.ssid -e wlan.fixed.beacon 2>/dev/null");
    // tshark 4.0 prints wlan.ssid as the SSID's bytes in hex ("alpha", "beta").
    EXPECT_EQ(out,
              "1234.000000567,0x0008,02:11:22:33:44:a1,616c706861,100\n"
              "1234.000000568,0x0008,02:11:22:33:44:b2,62657461,100\n")
        << out;
}

nl::PmsrResult one_range(std::uint8_t peer_octet, std::int64_t dist_mm) {
    nl::PmsrPeerResult peer;
    peer.addr = {0x02, 0, 0, 0, 0, peer_octet};
    nl::FtmResult fr;
    fr.dist_avg_mm = dist_mm;
    fr.dist_variance_mm2 = 40000;
    peer.ftm = fr;
    return {0, 1, 7, {peer}};
}

TEST(WriterPcap, FtmPcapReadsBackThroughTheFtmReaderAndTshark) {
    constexpr int kFamily = 0x21;
    test::TempDir dir;
    {
        RecordingWriter w(dir / "rec");
        const auto tap = [&](std::int64_t t_ns, const nl::NlMsg& msg) {
            const auto b = nl::message_bytes(msg.get());
            w.on_raw("d0", kFtmPcapStream, hal::mono_from_ns(t_ns),
                     {reinterpret_cast<const char*>(b.data()), b.size()});
        };
        tap(kT0, nl::build_family_announcement(kFamily));
        tap(kT0 + 10, nl::build_pmsr_result(kFamily, one_range(1, 4321)));
        tap(kT0 + 20, nl::build_pmsr_result(kFamily, one_range(2, 12000)));
        EXPECT_EQ(w.counters().records, 3u);
    }
    const auto file = dir / "rec/d0/ftm.pcap";
    nl::FtmPcapCounters c;
    const auto ranges = nl::read_ftm_pcap(file, "d0", c);
    ASSERT_EQ(ranges.size(), 2u);
    EXPECT_EQ(c.bad_records, 0u);
    EXPECT_EQ(hal::to_ns(ranges[0].t), kT0 + 10);
    EXPECT_DOUBLE_EQ(ranges[0].range_m, 4.321);
    EXPECT_DOUBLE_EQ(ranges[1].range_m, 12.0);
    EXPECT_EQ(ranges[1].bssid[5], 2);
    if (!have_tshark()) GTEST_SKIP() << "tshark not installed";
    const auto out = run("tshark -r '" + file.string() + "' -T fields -e frame.protocols 2>/dev/null");
    // The controller record first (genl's own family), then two nl80211 results.
    EXPECT_EQ(out, "netlink:genl:genl\nnetlink:genl:nl80211\nnetlink:genl:nl80211\n") << out;
}

TEST(WriterPcap, PacketsAPcapCannotHoldAreDropped) {
    test::TempDir dir;
    RecordingWriter w(dir / "rec");
    const auto frame = beacon_frame(1, "x");
    w.on_raw("d0", kWifiPcapStream, hal::mono_from_ns(-1), chars(frame));                    // before 0
    w.on_raw("d0", kWifiPcapStream, hal::mono_from_ns(0x1'0000'0000LL * hal::kNsPerSecond), chars(frame));
    w.on_raw("d0", kWifiPcapStream, hal::mono_from_ns(kT0), {});                              // empty
    const std::vector<char> huge(kPcapSnapLen + 1, 'x');
    w.on_raw("d0", kWifiPcapStream, hal::mono_from_ns(kT0), huge);
    // Two messages in one record (a whole recv() batch) and a runt.
    const auto announcement = nl::build_family_announcement(0x21);  // owns the bytes `two` views
    const auto two = nl::message_bytes(announcement.get());
    std::vector<std::uint8_t> batch(two.begin(), two.end());
    batch.insert(batch.end(), two.begin(), two.end());
    w.on_raw("d0", kFtmPcapStream, hal::mono_from_ns(kT0), chars(batch));
    w.on_raw("d0", kFtmPcapStream, hal::mono_from_ns(kT0), std::span<const char>("tiny", 4));
    EXPECT_EQ(w.counters().dropped, 6u);
    EXPECT_EQ(w.counters().records, 0u);
    w.on_raw("d0", kWifiPcapStream, hal::mono_from_ns(kT0), chars(frame));
    EXPECT_EQ(w.counters().records, 1u);
}

TEST(WriterPcap, FileIsAValidCaptureBeforeTheFirstFlush) {
    test::TempDir dir;
    RecordingWriter w(dir / "rec");
    w.on_raw("d0", kWifiPcapStream, hal::mono_from_ns(kT0), chars(beacon_frame(1, "x")));
    // The header is on disk at once; the record waits in the buffer.
    EXPECT_EQ(std::filesystem::file_size(dir / "rec/d0/wifi.pcap"), kPcapFileHeaderBytes);
    wifi::PcapReader reader(dir / "rec/d0/wifi.pcap");
    EXPECT_FALSE(reader.next());
    w.flush();
    wifi::PcapReader again(dir / "rec/d0/wifi.pcap");
    EXPECT_TRUE(again.next());
}

// Walks a pcap's records by their lengths: the bytes of whole records (header
// included) and how many there are; the rest is a torn tail.
std::size_t whole_records_end(const std::string& bytes, std::size_t& records) {
    std::size_t at = kPcapFileHeaderBytes;
    records = 0;
    while (at + kPcapRecordHeaderBytes <= bytes.size()) {
        std::uint32_t incl = 0;
        std::memcpy(&incl, bytes.data() + at + 8, 4);
        if (at + kPcapRecordHeaderBytes + incl > bytes.size()) break;
        at += kPcapRecordHeaderBytes + incl;
        ++records;
    }
    return at;
}

// Until the file holds more than its header (the child flushed once), or 20 s
// have passed (a child that never writes fails the test's last check).
void wait_for_first_flush(const std::filesystem::path& file) {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
    while (std::chrono::steady_clock::now() < deadline) {
        std::error_code ec;
        const auto size = std::filesystem::file_size(file, ec);
        if (!ec && size > kPcapFileHeaderBytes) return;
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
}

TEST(WriterPcap, KilledWriterLeavesWholeRecordsUpToAPageCut) {
    std::mt19937 rng(5150);
    test::TempDir dir;
    std::size_t max_records = 0;
    int torn = 0;
    for (int round = 0; round < 6; ++round) {
        const auto folder = dir / ("rec" + std::to_string(round));
        const auto kill_after = std::chrono::microseconds(2000 + rng() % 30'000);
        const pid_t pid = ::fork();
        ASSERT_GE(pid, 0);
        if (pid == 0) {
            RecordingWriter w(folder);
            for (std::uint64_t i = 0;; ++i) {  // varied sizes, so buffers end mid-way anywhere
                const auto f = beacon_frame(static_cast<std::uint8_t>(i), std::string(i % 32, 's'));
                w.on_raw("d0", kWifiPcapStream, hal::mono_from_ns(kT0 + static_cast<std::int64_t>(i)), chars(f));
                if (i % 97 == 0) w.flush();
            }
        }
        // The kill lands a random time after the child's first flush: under
        // ASan on a loaded machine a fixed delay from fork() can come before
        // the child has written anything at all.
        wait_for_first_flush(folder / "d0/wifi.pcap");
        std::this_thread::sleep_for(kill_after);
        ::kill(pid, SIGKILL);
        int status = 0;
        ::waitpid(pid, &status, 0);
        ASSERT_TRUE(WIFSIGNALED(status)) << status;
        const auto file = folder / "d0/wifi.pcap";
        // These two only when the wait above timed out (the last check then fails).
        if (!std::filesystem::exists(file)) continue;  // killed before the first record
        const std::string bytes = test::read_file(file);
        // Killed between creating the file and its header's one write(2): empty.
        if (bytes.size() < kPcapFileHeaderBytes) {
            EXPECT_EQ(bytes.size(), 0u) << "round " << round << ": torn file header";
            continue;
        }
        std::size_t records = 0;
        const std::size_t whole = whole_records_end(bytes, records);
        // The writer only ever writes whole records; the one way a tail is torn is
        // the kernel cutting a write(2) short when SIGKILL arrives, which it does at
        // a page boundary (docs/recording-pcap.md). Anything else is a framing bug.
        if (whole != bytes.size()) {
            EXPECT_EQ(bytes.size() % 4096, 0u) << "round " << round << ": torn tail not at a page boundary";
            // Less than one record: the longest the child writes has a 31-byte SSID
            // (93 bytes with its header; a bound of header + 64 failed when the
            // cut fell in a long record's last 13 bytes).
            EXPECT_LT(bytes.size() - whole, kPcapRecordHeaderBytes + beacon_frame(0, std::string(31, 's')).size())
                << "round " << round;
            ++torn;
        }
        std::size_t read = 0;
        try {
            wifi::PcapReader reader(file);
            while (reader.next()) ++read;
        } catch (const wifi::PcapError&) {  // the torn tail, after every whole record
        }
        EXPECT_EQ(read, records) << "round " << round;
        max_records = std::max(max_records, records);
    }
    EXPECT_GT(max_records, 0u) << "no round wrote anything: the kill test tested nothing";
    std::printf("WriterPcap: %d of 6 kills cut a write(2) at a page boundary\n", torn);
}

}  // namespace
}  // namespace seampos::drivers::replay
