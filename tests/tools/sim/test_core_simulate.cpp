// The orchestrator: a complete, readable recording; same seed, same bytes;
// a different seed, different numbers; refusing to write over a folder.
#include <gtest/gtest.h>

#include "core_support.hpp"
#include "drivers/replay/recording.hpp"
#include "tools/sim/simulate.hpp"

namespace seampos::sim {
namespace {

namespace fs = std::filesystem;

Scenario open_sky_short() {
    Scenario s = load_scenario(test::bundled_scenarios() / "gnss-open-sky.toml");
    s.duration_s = 60.0;
    return s;
}

std::map<std::string, std::string> files_of(const fs::path& dir) {
    std::map<std::string, std::string> out;
    for (const auto& e : fs::recursive_directory_iterator(dir)) {
        if (e.is_regular_file()) out[fs::relative(e.path(), dir).string()] = test::slurp(e.path());
    }
    return out;
}

TEST(Simulate, WritesAReadableRecording) {
    test::ScratchDir dir;
    const Scenario s = open_sky_short();
    const SimSummary sum = simulate(s, {}, dir.path() / "rec");
    EXPECT_EQ(sum.scenario, "gnss-open-sky");
    EXPECT_EQ(sum.seed, s.seed);
    EXPECT_DOUBLE_EQ(sum.device_seconds, 180.0);
    const auto m = drivers::replay::read_manifest(dir.path() / "rec");
    ASSERT_EQ(m.devices.size(), 3U);
    EXPECT_EQ(m.created_by, "seampos sim");
    ASSERT_TRUE(m.origin.has_value());
    EXPECT_DOUBLE_EQ(m.origin->lat_deg, 51.999);
    EXPECT_EQ(m.truth, "truth.csv");
    EXPECT_FALSE(m.aps.has_value());  // no APs in this scenario
    for (const auto& d : m.devices) {
        EXPECT_TRUE(d.has_stream("gnss.nmea"));
        EXPECT_TRUE(d.has_stream("pps.csv"));
        ASSERT_TRUE(d.nmea_initial_date.has_value());
        EXPECT_EQ(drivers::replay::format_iso_date(*d.nmea_initial_date), "2015-04-13");
        EXPECT_TRUE(d.bd_addr.has_value());
        const auto nmea = drivers::replay::read_nmea_file(dir.path() / "rec" / d.id / "gnss.nmea");
        EXPECT_EQ(nmea.report.bad, 0U);
        EXPECT_GT(nmea.records.size(), 61U * 5U);
        for (std::size_t i = 1; i < nmea.records.size(); ++i) {
            EXPECT_LT(nmea.records[i - 1].t_rx, nmea.records[i].t_rx);  // receive times strictly increase
        }
    }
    drivers::replay::ReadReport report;
    const auto truth = drivers::replay::read_truth_csv(dir.path() / "rec" / "truth.csv", report);
    EXPECT_EQ(report.bad, 0U);
    EXPECT_EQ(truth.size(), 601U * 3U);  // 10 rows a second, both ends, 3 devices
    EXPECT_EQ(hal::to_ns(truth.front().t), s.utc_start_ns);
    // The scenario copy loads and records the seed and model used.
    const Scenario copy = load_scenario(dir.path() / "rec" / kScenarioCopy);
    EXPECT_EQ(copy.name, "gnss-open-sky");
    EXPECT_EQ(copy.seed, s.seed);
    EXPECT_EQ(copy.devices.size(), 3U);
    std::uint64_t total = 0;
    for (const auto& f : sum.files) total += f.bytes;
    EXPECT_EQ(total, sum.total_bytes);
    EXPECT_GT(sum.total_bytes, 100'000U);
}

TEST(Simulate, SameSeedSameBytesOtherSeedOtherNumbers) {
    test::ScratchDir dir;
    const Scenario s = open_sky_short();
    simulate(s, {}, dir.path() / "a");
    simulate(s, {}, dir.path() / "b");
    SimOptions other;
    other.seed = s.seed + 1;
    simulate(s, other, dir.path() / "c");
    const auto a = files_of(dir.path() / "a");
    const auto b = files_of(dir.path() / "b");
    const auto c = files_of(dir.path() / "c");
    EXPECT_EQ(a, b);
    ASSERT_TRUE(c.contains("square1/gnss.nmea"));
    EXPECT_NE(a.at("square1/gnss.nmea"), c.at("square1/gnss.nmea"));
    EXPECT_NE(a.at("random2/gnss.nmea"), c.at("random2/gnss.nmea"));
    EXPECT_NE(a.at("truth.csv"), c.at("truth.csv"));  // the random walker goes elsewhere
}

TEST(Simulate, RealisticModelChangesOnlyTheErrors) {
    test::ScratchDir dir;
    const Scenario s = open_sky_short();
    simulate(s, {}, dir.path() / "t");
    SimOptions realistic;
    realistic.error_model = ErrorModel::Realistic;
    simulate(s, realistic, dir.path() / "r");
    EXPECT_EQ(test::slurp(dir.path() / "t" / "truth.csv"), test::slurp(dir.path() / "r" / "truth.csv"));
    EXPECT_NE(test::slurp(dir.path() / "t" / "static0" / "gnss.nmea"),
              test::slurp(dir.path() / "r" / "static0" / "gnss.nmea"));
    EXPECT_NE(test::slurp(dir.path() / "r" / kScenarioCopy).find("realistic"), std::string::npos);
}

TEST(Simulate, RefusesAFolderThatIsNotEmpty) {
    test::ScratchDir dir;
    dir.write("keep.txt", "mine");
    EXPECT_THROW(simulate(open_sky_short(), {}, dir.path()), drivers::replay::RecordingError);
    EXPECT_EQ(test::slurp(dir.path() / "keep.txt"), "mine");
}

}  // namespace
}  // namespace seampos::sim
