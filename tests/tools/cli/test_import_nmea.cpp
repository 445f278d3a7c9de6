#include <gtest/gtest.h>

#include <cstdio>

#include "drivers/replay/replay_source.hpp"
#include "tests/drivers/replay/support.hpp"
#include "support/shared_data.hpp"
#include "tools/import_nmea.hpp"
#include "tools/nmea_writer.hpp"

namespace seampos {
namespace {

using tools::import_nmea_log;
using tools::ImportOptions;

constexpr std::int64_t kMs = 1'000'000;
constexpr std::int64_t kS = 1'000'000'000;

std::string s(const std::string& body) { return tools::nmea::sentence(body); }

TEST(ImportNmea, TimesFollowTheSentencesAndKeepOrder) {
    const std::string log = "# Name: test\n# Date: 2015-04-13\n#\n" +
                            s("GPGGA,202640.000,4404.1306,N,12118.8515,W,2,10,0.98,1127.7,M,-19.6,M,,") + "\r\n" +
                            s("GPGSA,A,3,20,16,,,,,,,,,,,1.64,0.98,1.31") + "\r\n" +
                            s("GPRMC,202640.000,A,4404.1306,N,12118.8515,W,0.03,225.97,130415,,,D") + "\r\n" +
                            "\r\n" + s("GPGGA,202641.500,4404.1306,N,12118.8515,W,2,10,0.98,1127.7,M,-19.6,M,,") +
                            "\n" + " odd line kept\n" + s("GPGLL,4404.1306,N,12118.8515,W,202643.000,A") + "\n";
    ImportOptions o;
    o.t0_ns = 5 * kS;
    const auto r = import_nmea_log(log, o);
    ASSERT_TRUE(r.initial_date.has_value());
    EXPECT_EQ(r.initial_date->year(), std::chrono::year{2015});
    EXPECT_EQ(r.comment_lines, 3u);
    EXPECT_EQ(r.blank_lines, 1u);
    ASSERT_EQ(r.records.size(), 6u);
    const std::vector<std::int64_t> want{5 * kS, 5 * kS + kMs, 5 * kS + 2 * kMs, 6 * kS + 500 * kMs,
                                         6 * kS + 501 * kMs, 8 * kS};
    for (std::size_t i = 0; i < want.size(); ++i) EXPECT_EQ(r.records[i].t_mono_ns, want[i]) << i;
    EXPECT_EQ(r.records[0].bytes.find('\r'), std::string::npos);  // CR stripped
    EXPECT_EQ(r.records[4].bytes, " odd line kept");
}

TEST(ImportNmea, MidnightRollsOverAndBadTimesDoNotMoveTheClock) {
    const std::string log = s("GPZDA,235959.000,12,04,2015,,") + "\n" +
                            "$GPGGA,120000.000,4404.1306,N,12118.8515,W,2,10,0.98,1127.7,M,-19.6,M,,*00\n" +
                            s("GPZDA,000001.000,13,04,2015,,") + "\n" + s("GPZDA,000000.000,13,04,2015,,") + "\n";
    const auto r = import_nmea_log(log, ImportOptions{});
    ASSERT_EQ(r.records.size(), 4u);
    const std::int64_t t0 = r.records[0].t_mono_ns;
    EXPECT_EQ(r.records[1].t_mono_ns - t0, kMs);       // bad checksum: its time is ignored
    EXPECT_EQ(r.records[2].t_mono_ns - t0, 2 * kS);    // across midnight
    EXPECT_EQ(r.records[3].t_mono_ns - t0, 2 * kS + kMs);  // time went back: order kept
    EXPECT_FALSE(r.initial_date.has_value());
}

TEST(ImportNmea, TimeOfDayOnlyFromSentencesThatCarryIt) {
    EXPECT_EQ(tools::sentence_time_of_day_ns(s("GPRMC,010203.25,A,,,,,,,010115,,")), (3723 * kS + 250 * kMs));
    EXPECT_FALSE(tools::sentence_time_of_day_ns(s("GPGSA,A,3,,,,,,,,,,,,,1.0,1.0,1.0")).has_value());
    EXPECT_FALSE(tools::sentence_time_of_day_ns(s("PMTK,010203.25")).has_value());
    EXPECT_FALSE(tools::sentence_time_of_day_ns(s("GPGGA,250000.00,,,,,0,,,,,,,,")).has_value());
    EXPECT_FALSE(tools::sentence_time_of_day_ns("GPGGA,010203.00").has_value());
}

// The real gpsd regression log, through the installed command and then replayed.
TEST(ImportNmea, GpsdLogImportsAndReplays) {
    SEAMPOS_REQUIRE_SHARED(log, "data/gpsd-regress/mt3339.log");
    test::TempDir dir;
    const auto out = dir / "rec";
    const std::string cmd = std::string(SEAMPOS_CLI_PATH) + " import-nmea " + log.string() + " " +
                            out.string() + " --device mt > /dev/null";
    ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
    const auto m = drivers::replay::read_manifest(out);
    ASSERT_EQ(m.devices.size(), 1u);
    ASSERT_TRUE(m.devices[0].nmea_initial_date.has_value());
    EXPECT_EQ(drivers::replay::format_iso_date(*m.devices[0].nmea_initial_date), "2015-04-13");

    std::size_t data_lines = 0;
    const std::string text = test::read_file(log);
    for (std::size_t pos = 0; pos < text.size();) {
        auto lf = text.find('\n', pos);
        if (lf == std::string::npos) lf = text.size();
        if (lf > pos && text[pos] != '#') ++data_lines;
        pos = lf + 1;
    }
    const auto file = drivers::replay::read_nmea_file(out / "mt" / "gnss.nmea");
    EXPECT_EQ(file.report.bad, 0u);
    ASSERT_EQ(file.records.size(), data_lines);
    for (std::size_t i = 1; i < file.records.size(); ++i) {
        EXPECT_GT(file.records[i].t_rx, file.records[i - 1].t_rx) << i;
    }

    test::CollectingSink sink;
    drivers::replay::ReplaySource src(out, {.rate = 1.0, .fast = true, .device = "", .max_records_per_wake = 64},
                                      sink);
    src.start(hal::mono_from_ns(0));
    while (!src.finished()) src.on_wake(hal::mono_from_ns(0));
    const auto fixes = sink.of<hal::GnssFix>();
    ASSERT_GE(fixes.size(), 10u);
    // Receive times are spaced as the fixes' own UTC times (within one epoch).
    for (const auto& f : fixes) {
        ASSERT_TRUE(f.t_utc.has_value());
        const auto d_rx = f.t_rx - fixes.front().t_rx;
        const auto d_utc = *f.t_utc - *fixes.front().t_utc;
        EXPECT_LT(std::abs((d_rx - d_utc).count()), 1'100 * kMs);
    }
    EXPECT_EQ(test::counter(src.counters(), "dropped_bad_checksum"), 0u);
}

}  // namespace
}  // namespace seampos
