#include <gtest/gtest.h>

#include <GeographicLib/LocalCartesian.hpp>
#include <cmath>
#include <map>

#include "drivers/replay/replay_source.hpp"
#include "tests/drivers/replay/support.hpp"
#include "tools/demo.hpp"
#include "tools/nmea_writer.hpp"

namespace seampos {
namespace {

using tools::DemoOptions;
using tools::generate_demo;

TEST(Demo, SameSeedSameBytesOtherSeedOtherErrors) {
    const DemoOptions o;
    const auto a = generate_demo(o);
    const auto b = generate_demo(o);
    ASSERT_EQ(a.nmea.size(), b.nmea.size());
    for (std::size_t i = 0; i < a.nmea.size(); ++i) {
        EXPECT_EQ(a.nmea[i].bytes, b.nmea[i].bytes);
        EXPECT_EQ(a.nmea[i].t_mono_ns, b.nmea[i].t_mono_ns);
    }
    DemoOptions other = o;
    other.seed = o.seed + 1;
    const auto c = generate_demo(other);
    ASSERT_EQ(c.nmea.size(), a.nmea.size());
    std::size_t differing = 0;
    for (std::size_t i = 0; i < a.nmea.size(); ++i) differing += a.nmea[i].bytes != c.nmea[i].bytes;
    EXPECT_GT(differing, a.nmea.size() / 3);  // GGA and RMC carry the seeded errors
}

TEST(Demo, WrittenFolderIsDeterministicAndMatchesTheBuiltOne) {
    test::TempDir dir;
    const DemoOptions o;
    tools::write_demo(generate_demo(o), o, dir / "a");
    tools::write_demo(generate_demo(o), o, dir / "b");
    for (const char* f : {"recording.json", "truth.csv", "dev0/gnss.nmea", "dev0/pps.csv"}) {
        const std::string a = test::read_file(dir / "a" / f);
        EXPECT_FALSE(a.empty()) << f;
        EXPECT_EQ(a, test::read_file(dir / "b" / f)) << f;
        // The demo_recording build step ran the same generator with the same defaults.
        EXPECT_EQ(a, test::read_file(std::filesystem::path(SEAMPOS_DEMO_DIR) / f)) << f;
    }
}

TEST(Demo, SentencesAreValidAndTheWalkIsAClosedLoop) {
    const DemoOptions o;
    const auto d = generate_demo(o);
    for (std::size_t i = 0; i < d.nmea.size(); ++i) {
        EXPECT_TRUE(tools::nmea::checksum_ok(d.nmea[i].bytes)) << d.nmea[i].bytes;
        if (i > 0) {
            EXPECT_GT(d.nmea[i].t_mono_ns, d.nmea[i - 1].t_mono_ns);
        }
    }
    ASSERT_EQ(d.truth.size(), d.pps_mono_ns.size());
    const double duration_s = static_cast<double>(hal::to_ns(d.truth.back().t) - hal::to_ns(d.truth.front().t)) / 1e9;
    EXPECT_GE(duration_s, 120.0);
    EXPECT_LE(duration_s, 180.0);
    const auto start = tools::loop_point(o, 0.0);
    const auto end = tools::loop_point(o, 2.0 * (o.block_east_m + o.block_north_m));
    EXPECT_NEAR(start.east_m, end.east_m, 1e-9);
    EXPECT_NEAR(start.north_m, end.north_m, 1e-9);
    for (std::size_t i = 1; i < d.truth.size(); ++i) {
        const double step = std::hypot(d.truth[i].east_m - d.truth[i - 1].east_m,
                                       d.truth[i].north_m - d.truth[i - 1].north_m);
        EXPECT_LE(step, o.speed_mps + 1e-9);  // corners cut the straight-line step
        EXPECT_GT(step, 0.9);
    }
}

// Replays the demo through the real decoder and scores it against truth.csv.
TEST(Demo, ErrorsAndClockFollowTheDocumentedModel) {
    const std::filesystem::path dir = SEAMPOS_DEMO_DIR;
    test::CollectingSink sink;
    drivers::replay::ReplaySource src(dir, {.rate = 1.0, .fast = true, .device = "", .max_records_per_wake = 64},
                                      sink);
    src.start(hal::mono_from_ns(0));
    while (!src.finished()) src.on_wake(hal::mono_from_ns(0));
    EXPECT_EQ(test::counter(src.counters(), "dropped_bad_checksum"), 0u);
    const auto& m = src.manifest();
    ASSERT_TRUE(m.origin.has_value());
    drivers::replay::ReadReport report;
    std::map<std::int64_t, drivers::replay::TruthRow> truth;
    for (auto& r : drivers::replay::read_truth_csv(dir / m.truth.value(), report)) truth[hal::to_ns(r.t)] = r;
    const GeographicLib::LocalCartesian frame(m.origin->lat_deg, m.origin->lon_deg, m.origin->h_m);
    const auto fixes = sink.of<hal::GnssFix>();
    ASSERT_EQ(fixes.size(), truth.size());
    double sum_e2 = 0, sum_n2 = 0;
    for (const auto& f : fixes) {
        ASSERT_TRUE(f.t_utc && f.lat_deg && f.lon_deg && f.alt_msl_m && f.geoid_sep_m);
        const auto it = truth.find(hal::to_ns(*f.t_utc));
        ASSERT_NE(it, truth.end());
        double e = 0, n = 0, u = 0;
        frame.Forward(*f.lat_deg, *f.lon_deg, *f.alt_msl_m + *f.geoid_sep_m, e, n, u);
        sum_e2 += (e - it->second.east_m) * (e - it->second.east_m);
        sum_n2 += (n - it->second.north_m) * (n - it->second.north_m);
        ASSERT_TRUE(f.errors && f.errors->std_lat_m);
        EXPECT_DOUBLE_EQ(*f.errors->std_lat_m, 1.5);
    }
    // Correlated errors (tau 20 s over ~143 s) leave few independent samples: wide bounds.
    const double rms_e = std::sqrt(sum_e2 / static_cast<double>(fixes.size()));
    const double rms_n = std::sqrt(sum_n2 / static_cast<double>(fixes.size()));
    EXPECT_GT(rms_e, 0.4);
    EXPECT_LT(rms_e, 3.5);
    EXPECT_GT(rms_n, 0.4);
    EXPECT_LT(rms_n, 3.5);
    // PPS edges: one per UTC second on a device clock running 20 ppm fast.
    const auto pps = sink.of<hal::PpsEdge>();
    ASSERT_EQ(pps.size(), truth.size());
    const double span_mono = static_cast<double>((pps.back().t_assert - pps.front().t_assert).count());
    const double span_utc = static_cast<double>(pps.size() - 1) * 1e9;
    EXPECT_NEAR((span_mono / span_utc - 1.0) * 1e6, 20.0, 0.01);
}

}  // namespace
}  // namespace seampos
