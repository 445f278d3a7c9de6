#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include "drivers/replay/recording.hpp"
#include "drivers/replay/replay_source.hpp"
#include "support.hpp"

namespace seampos {
namespace {

using drivers::replay::RecordingWriter;
using drivers::replay::ReplayOptions;
using drivers::replay::ReplaySource;
using test::CollectingSink;
using test::TempDir;

void tap_line(RecordingWriter& w, const std::string& dev, std::int64_t t, std::string_view bytes,
              std::string_view stream = "gnss.nmea") {
    w.on_raw(dev, stream, hal::mono_from_ns(t), std::span<const char>(bytes.data(), bytes.size()));
}

// Every byte value but LF, which frames records.
std::string odd_bytes() {
    std::string s;
    for (int c = 0; c < 256; ++c) {
        if (c != '\n') s += static_cast<char>(c);
    }
    return s;
}

const std::vector<std::string> kLines{
    "$GPGGA,202640.000,4404.1306,N,12118.8515,W,2,10,0.98,1127.7,M,-19.6,M,0000,0000*6C",
    "$GPRMC,202640.000,A,4404.1306,N,12118.8515,W,0.03,225.97,130415,,,D*73",
    "$GPGGA,202641.000,4404.1305,N,12118.8515,W,2,11,0.83,1127.7,M,-19.6,M,0000,0000*65",
    "$GPRMC,202641.000,A,4404.1305,N,12118.8515,W,0.01,201.71,130415,,,D*7D",
};

TEST(RecordingRoundTrip, BytesAndTimesComeBackIdentical) {
    TempDir dir;
    const auto rec = dir / "rec";
    std::vector<std::pair<std::int64_t, std::string>> sent;
    {
        RecordingWriter w(rec, "test");
        w.add_device("dev0");
        std::int64_t t = 5'000'000'000;
        for (const auto& l : kLines) sent.emplace_back(t += 100'000'000, l);
        sent.emplace_back(t += 1, odd_bytes());
        sent.emplace_back(t += 1, "");
        sent.emplace_back(t += 1, " leading space and trailing CR\r");
        for (const auto& [ts, bytes] : sent) tap_line(w, "dev0", ts, bytes);
        tap_line(w, "dev0", t, "has\nLF");  // cannot be stored: dropped and counted
        EXPECT_EQ(w.counters().dropped, 1u);
        EXPECT_EQ(w.counters().records, sent.size());
    }  // destructor flushes
    const auto file = drivers::replay::read_nmea_file(rec / "dev0" / "gnss.nmea");
    EXPECT_EQ(file.report.bad, 0u);
    ASSERT_EQ(file.records.size(), sent.size());
    for (std::size_t i = 0; i < sent.size(); ++i) {
        EXPECT_EQ(hal::to_ns(file.records[i].t_rx), sent[i].first) << i;
        EXPECT_EQ(file.records[i].line, sent[i].second) << i;
    }
    const auto m = drivers::replay::read_manifest(rec);
    ASSERT_NE(m.find_device("dev0"), nullptr);
    EXPECT_EQ(m.find_device("dev0")->streams, std::vector<std::string>{"gnss.nmea"});
}

TEST(RecordingRoundTrip, ReplayEmitsFixesAndPpsAtRecordedTimes) {
    TempDir dir;
    const auto rec = dir / "rec";
    {
        RecordingWriter w(rec, "test");
        tap_line(w, "gps", 1'000'000'000, "t_assert_ns,sequence is not a row", "bt.btsnoop");
        tap_line(w, "gps", 1'000'000'000, "1000000000,7", "pps.csv");
        tap_line(w, "gps", 1'100'000'000, kLines[0]);
        tap_line(w, "gps", 1'150'000'000, kLines[1]);
        tap_line(w, "gps", 2'000'000'000, "2000000000,8", "pps.csv");
        tap_line(w, "gps", 2'100'000'000, kLines[2]);
        tap_line(w, "gps", 2'150'000'000, kLines[3]);
        EXPECT_EQ(w.counters().dropped, 1u);  // unsupported stream
    }
    CollectingSink sink;
    ReplaySource src(rec, ReplayOptions{.rate = 1.0, .fast = true, .device = "", .max_records_per_wake = 64},
                     sink);
    EXPECT_EQ(src.device(), "gps");
    src.start(hal::mono_from_ns(77));
    while (!src.finished()) src.on_wake(hal::mono_from_ns(78));
    const auto pps = sink.of<hal::PpsEdge>();
    ASSERT_EQ(pps.size(), 2u);
    EXPECT_EQ(hal::to_ns(pps[0].t_assert), 1'000'000'000);
    EXPECT_EQ(pps[1].sequence, 8u);
    const auto fixes = sink.of<hal::GnssFix>();
    ASSERT_EQ(fixes.size(), 2u);
    for (const auto& f : fixes) {
        EXPECT_EQ(f.device, "gps");
        // Recorded receive times, not the replay's wall clock (77/78 ns).
        EXPECT_GE(hal::to_ns(f.t_rx), 1'100'000'000);
        EXPECT_LE(hal::to_ns(f.t_rx), 2'150'000'000);
        ASSERT_TRUE(f.lat_deg.has_value());
        EXPECT_NEAR(*f.lat_deg, 44.0 + 4.1305 / 60.0, 1e-4);
    }
    // PPS 8 comes between the two epochs' sentences.
    std::size_t pps8 = 0, fix2 = 0;
    for (std::size_t i = 0; i < sink.all.size(); ++i) {
        if (auto* p = std::get_if<hal::PpsEdge>(&sink.all[i]); p && p->sequence == 8) pps8 = i;
        if (std::holds_alternative<hal::GnssFix>(sink.all[i])) fix2 = i;
    }
    EXPECT_LT(pps8, fix2);
    const auto kinds = sink.event_kinds();
    ASSERT_EQ(kinds.size(), 2u);
    EXPECT_EQ(kinds.front(), hal::SourceEvent::Kind::Opened);
    EXPECT_EQ(kinds.back(), hal::SourceEvent::Kind::Finished);
    EXPECT_EQ(test::counter(src.counters(), "records"), 6u);
    EXPECT_EQ(test::counter(src.counters(), "bad_records"), 0u);
    EXPECT_EQ(test::counter(src.counters(), "pps_edges"), 2u);
    EXPECT_EQ(test::counter(src.counters(), "lines"), 4u);
}

TEST(RecordingWriter, RefusesAFolderThatHoldsARecording) {
    TempDir dir;
    { RecordingWriter w(dir / "rec"); }
    EXPECT_THROW(RecordingWriter(dir / "rec"), drivers::replay::RecordingError);
}

TEST(RecordingWriter, DeviceIdsMustNameAFolderInsideTheRecording) {
    TempDir dir;
    RecordingWriter w(dir / "rec");
    EXPECT_THROW(w.add_device(".."), drivers::replay::RecordingError);
    EXPECT_THROW(w.add_device(""), drivers::replay::RecordingError);
    tap_line(w, "../escape", 1, kLines[0]);  // from a driver's read path: counted, not thrown
    EXPECT_EQ(w.counters().write_errors, 1u);
    EXPECT_EQ(w.counters().records, 0u);
    EXPECT_FALSE(std::filesystem::exists(dir / "escape"));
    EXPECT_TRUE(drivers::replay::read_manifest(dir / "rec").devices.empty());
}

TEST(RecordingWriter, AKilledWriterLosesOnlyTheUnflushedBuffer) {
    TempDir dir;
    const auto rec = dir / "rec";
    const pid_t pid = ::fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {
        RecordingWriter w(rec, "test");
        for (int i = 0; i < 10; ++i) tap_line(w, "dev0", 1000 + i, kLines[0]);
        w.flush();
        for (int i = 10; i < 20; ++i) tap_line(w, "dev0", 1000 + i, kLines[1]);
        ::kill(::getpid(), SIGKILL);  // no destructor, no flush
        ::_exit(3);
    }
    int status = 0;
    ASSERT_EQ(::waitpid(pid, &status, 0), pid);
    ASSERT_TRUE(WIFSIGNALED(status));
    const auto m = drivers::replay::read_manifest(rec);
    ASSERT_NE(m.find_device("dev0"), nullptr);
    const auto file = drivers::replay::read_nmea_file(rec / "dev0" / "gnss.nmea");
    EXPECT_EQ(file.report.bad, 0u);
    ASSERT_EQ(file.records.size(), 10u);
    EXPECT_EQ(hal::to_ns(file.records.back().t_rx), 1009);
}

TEST(ReplaySource, BadRecordsAreCountedAndTheRestReplayed) {
    TempDir dir;
    const auto rec = dir / "rec";
    test::write_file(rec / "recording.json",
                     R"({"format":"seampos-recording","version":1,"devices":[{"id":"a","streams":["gnss.nmea"]}]})");
    test::write_file(rec / "a" / "gnss.nmea", "10 " + kLines[0] + "\nnonsense\n20 " + kLines[1] + "\n");
    CollectingSink sink;
    ReplaySource src(rec, ReplayOptions{.rate = 1.0, .fast = true, .device = "a", .max_records_per_wake = 64},
                     sink);
    ASSERT_EQ(src.bad_lines().size(), 1u);
    EXPECT_EQ(src.bad_lines()[0].line, 2u);
    src.start(hal::mono_from_ns(0));
    src.on_wake(hal::mono_from_ns(0));
    EXPECT_TRUE(src.finished());
    EXPECT_EQ(test::counter(src.counters(), "bad_records"), 1u);
    EXPECT_EQ(test::counter(src.counters(), "records"), 2u);
    EXPECT_EQ(sink.of<hal::GnssFix>().size(), 1u);
}

TEST(ReplaySource, ConstructorErrorsAreClear) {
    TempDir dir;
    CollectingSink sink;
    test::write_file(dir / "recording.json",
                     R"({"format":"seampos-recording","version":1,"devices":[{"id":"a","streams":["gnss.nmea"]}]})");
    auto message = [&](ReplayOptions o) {
        try {
            ReplaySource s(dir.path(), o, sink);
        } catch (const drivers::replay::RecordingError& e) {
            return std::string(e.what());
        }
        return std::string();
    };
    EXPECT_NE(message({.rate = 1.0, .fast = false, .device = "b", .max_records_per_wake = 64})
                  .find("no device \"b\" (the recording has: a)"),
              std::string::npos);
    EXPECT_NE(message({.rate = 1.0, .fast = false, .device = "a", .max_records_per_wake = 64}).find("gnss.nmea"),
              std::string::npos);  // listed but missing
    EXPECT_NE(message({.rate = 0.0, .fast = false, .device = "", .max_records_per_wake = 64}).find("rate"),
              std::string::npos);
}

}  // namespace
}  // namespace seampos
