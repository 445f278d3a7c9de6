// seampos eval on the demo recording, on a two-device copy of it (merge and
// the in-process peer link), and the truth reader's zone column.
#include <gtest/gtest.h>

#include <cmath>

#include "drivers/replay/recording.hpp"
#include "eval_support.hpp"
#include "tools/eval/eval.hpp"
#include "tools/eval/eval_peer_bus.hpp"
#include "tools/eval/eval_replay.hpp"
#include "tools/eval/eval_truth.hpp"

namespace seampos {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

TEST(EvalDemo, ScoresEveryEpochAndAgreesWithItsOwnSeries) {
    eval::EvalOptions options;
    options.series = true;
    const json e = eval::evaluate_recording(test::demo_dir(), options);
    drivers::replay::ReadReport report;
    const auto truth = drivers::replay::read_truth_csv(test::demo_dir() / "truth.csv", report);
    ASSERT_FALSE(truth.empty());
    const auto n = truth.size();

    EXPECT_EQ(e["overall"]["fixes"], n);
    EXPECT_EQ(e["overall"]["epochs"], n);
    EXPECT_DOUBLE_EQ(e["overall"]["availability"].get<double>(), 1.0);
    EXPECT_EQ(e["by_module"].size(), 1u);
    EXPECT_EQ(e["by_module"]["gnss"]["fixes"], n);
    EXPECT_EQ(e["by_device"]["dev0"]["fixes"], n);
    EXPECT_EQ(e["by_zone"][eval::kUnknownZone]["fixes"], n);  // demo truth has no zone column
    EXPECT_TRUE(e["overall"]["crlb_rmse_m"].is_null());         // no scenario.toml: noise unknown
    EXPECT_TRUE(e["thesis"].empty());
    EXPECT_TRUE(e["aps"].empty());
    EXPECT_EQ(e["run"]["peer_published"], n);  // every dated fix goes out, nobody to hear it
    EXPECT_EQ(e["run"]["peer_delivered"], 0);

    // Recompute RMSE and each error from the series against truth.csv itself.
    const auto& fixes = e["series"]["devices"][0]["fixes"];
    ASSERT_EQ(fixes.size(), n);
    double sum2 = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
        const double t_s = fixes[i][0].get<double>();
        EXPECT_NEAR(t_s, static_cast<double>(hal::to_ns(truth[i].t) - hal::to_ns(truth[0].t)) * 1e-9, 1e-9);
        const double err = std::hypot(fixes[i][1].get<double>() - truth[i].east_m,
                                      fixes[i][2].get<double>() - truth[i].north_m);
        EXPECT_NEAR(fixes[i][4].get<double>(), err, 1e-9);
        EXPECT_EQ(fixes[i][3], "gnss");
        sum2 += err * err;
    }
    EXPECT_NEAR(e["overall"]["rmse_m"].get<double>(), std::sqrt(sum2 / static_cast<double>(n)), 1e-9);
    const auto& o = e["overall"];
    EXPECT_LE(o["cep50_m"].get<double>(), o["cep95_m"].get<double>());
    EXPECT_LE(o["mean_m"].get<double>(), o["rmse_m"].get<double>());
    // The demo's GST sigmas are the injected ones (1.5 m per axis): the NEES is finite and positive.
    EXPECT_GT(o["nees_per_dof"].get<double>(), 0.0);
    EXPECT_EQ(o["nees_fixes"], n);
}

TEST(EvalDemo, ModuleFilterAndReport) {
    eval::EvalOptions options;
    options.modules = {"sils"};
    const json e = eval::evaluate_recording(test::demo_dir(), options);
    EXPECT_EQ(e["overall"]["fixes"], 0);
    EXPECT_DOUBLE_EQ(e["overall"]["availability"].get<double>(), 0.0);
    EXPECT_EQ(e["by_module"]["sils"]["fixes"], 0);
    EXPECT_FALSE(e.contains("series"));
    EXPECT_GT(e["run"]["fixes_filtered"].get<int>(), 0);
    const std::string text = eval::format_report(eval::evaluate_recording(test::demo_dir(), {}));
    EXPECT_NE(text.find("overall"), std::string::npos);
    EXPECT_NE(text.find("module gnss"), std::string::npos);
    EXPECT_NE(text.find("device dev0"), std::string::npos);
}

// A copy of the demo with a second device whose clock booted 1000 s later.
void write_two_device_copy(const fs::path& out) {
    const fs::path demo = test::demo_dir();
    fs::create_directories(out / "dev0");
    fs::create_directories(out / "dev1");
    for (const char* f : {"gnss.nmea", "pps.csv"}) fs::copy_file(demo / "dev0" / f, out / "dev0" / f);
    const std::int64_t shift = 1000LL * 1'000'000'000LL;
    std::istringstream nmea(test::slurp(demo / "dev0/gnss.nmea"));
    std::string shifted, line;
    while (std::getline(nmea, line)) {
        const auto sp = line.find(' ');
        shifted += std::to_string(std::stoll(line.substr(0, sp)) + shift) + line.substr(sp) + "\n";
    }
    test::write_text(out / "dev1/gnss.nmea", shifted);
    std::istringstream pps(test::slurp(demo / "dev0/pps.csv"));
    std::getline(pps, line);
    shifted = line + "\n";
    while (std::getline(pps, line)) {
        const auto c = line.find(',');
        shifted += std::to_string(std::stoll(line.substr(0, c)) + shift) + line.substr(c) + "\n";
    }
    test::write_text(out / "dev1/pps.csv", shifted);
    std::string truth = test::slurp(demo / "truth.csv");
    std::istringstream rows(truth);
    std::getline(rows, line);
    while (std::getline(rows, line)) {
        truth += line.replace(line.find(",dev0,"), 6, ",dev1,") + "\n";
    }
    test::write_text(out / "truth.csv", truth);
    auto m = drivers::replay::read_manifest(demo);
    m.devices.push_back(m.devices.front());
    m.devices.back().id = "dev1";
    drivers::replay::write_manifest(out, m);
}

TEST(EvalPeers, TwoDevicesHearEachOtherAndScoreAlike) {
    test::EvalTempDir dir;
    write_two_device_copy(dir.path());
    const auto manifest = drivers::replay::read_manifest(dir.path());
    const auto run = eval::replay_recording(dir.path(), manifest);
    ASSERT_EQ(run.devices.size(), 2u);
    const auto n = run.devices[0].fixes.size();
    ASSERT_GT(n, 0u);
    EXPECT_EQ(run.devices[1].fixes.size(), n);
    EXPECT_EQ(run.peer_published, 2 * n);
    EXPECT_EQ(run.peer_delivered, 2 * n);
    EXPECT_EQ(run.devices[0].counters.peer_received, n);
    EXPECT_EQ(run.devices[1].counters.peer_received, n);

    const json e = eval::evaluate_recording(dir.path(), {});
    EXPECT_EQ(e["overall"]["fixes"], 2 * n);
    EXPECT_DOUBLE_EQ(e["by_device"]["dev0"]["rmse_m"].get<double>(), e["by_device"]["dev1"]["rmse_m"].get<double>());
    EXPECT_DOUBLE_EQ(e["overall"]["rmse_m"].get<double>(), e["by_device"]["dev0"]["rmse_m"].get<double>());
}

struct Spy final : engine::PeerReceiver {
    std::vector<engine::PeerMessage> got;
    void on_peer_message(const engine::PeerMessage& m) override { got.push_back(m); }
};

TEST(EvalPeers, BusDeliversToEveryoneButTheSenderInOrder) {
    eval::InProcessPeerBus bus;
    Spy a, b, c;
    const std::size_t la = bus.attach(a);
    bus.attach(b);
    const std::size_t lc = bus.attach(c);
    engine::PeerMessage m;
    m.sender = "a";
    m.sequence = 1;
    engine::PeerMessage m2 = m;
    m2.sequence = 2;
    bus.send(la, {m, m2});
    m.sender = "c";
    bus.send(lc, {m});
    EXPECT_TRUE(b.got.empty());  // nothing before deliver()
    EXPECT_EQ(bus.published(), 3u);
    EXPECT_EQ(bus.deliver(), 6u);
    ASSERT_EQ(b.got.size(), 3u);
    EXPECT_EQ(b.got[0].sender, "a");
    EXPECT_EQ(b.got[0].sequence, 1u);
    EXPECT_EQ(b.got[1].sequence, 2u);
    EXPECT_EQ(b.got[2].sender, "c");
    ASSERT_EQ(a.got.size(), 1u);
    EXPECT_EQ(a.got[0].sender, "c");
    ASSERT_EQ(c.got.size(), 2u);
    EXPECT_EQ(c.got[0].sender, "a");
    EXPECT_EQ(bus.deliver(), 0u);  // each message goes out once
}

TEST(EvalPeers, EngineKeepsTheNewestPeerFixAndDropsReplays) {
    engine::Engine e{engine::EngineConfig{}};
    engine::PeerMessage m;
    m.sender = "p1";
    m.sequence = 5;
    m.body = engine::PeerGnssFix{hal::utc_from_ns(7), 52.0, -1.0, 100.0, Eigen::Matrix3d::Identity()};
    e.on_peer_message(m);
    m.sequence = 5;  // replayed
    std::get<engine::PeerGnssFix>(m.body).lat_deg = 10.0;
    e.on_peer_message(m);
    m.version = 99;  // unknown version
    m.sequence = 6;
    e.on_peer_message(m);
    EXPECT_EQ(e.counters().peer_received, 1u);
    EXPECT_EQ(e.counters().peer_dropped, 2u);
    ASSERT_EQ(e.peer_fixes().count("p1"), 1u);
    EXPECT_DOUBLE_EQ(e.peer_fixes().at("p1").lat_deg, 52.0);
}

TEST(EvalTruth, ZoneColumnIsReadWhenPresentAndInterpolationIsLinear) {
    test::EvalTempDir dir;
    test::write_text(dir.path() / "z.csv",
                     "t_ns,device,east_m,north_m,up_m,zone\n"
                     "2000000000,a,10,0,0,2-walls\n"
                     "1000000000,a,0,0,0,outdoor\n"
                     "3000000000,a,10,20,0\n");
    test::write_text(dir.path() / "plain.csv", "t_ns,device,east_m,north_m,up_m\n1,a,0,0,0\n");
    drivers::replay::ReadReport report;
    std::vector<std::string> zones;
    const auto rows = drivers::replay::read_truth_csv(dir.path() / "z.csv", report, &zones);
    ASSERT_EQ(rows.size(), 3u);
    ASSERT_EQ(zones.size(), 3u);
    EXPECT_EQ(zones[0], "2-walls");
    EXPECT_EQ(zones[2], "");  // short row: no zone, not dropped
    zones.clear();
    EXPECT_EQ(drivers::replay::read_truth_csv(dir.path() / "plain.csv", report, &zones).size(), 1u);
    ASSERT_EQ(zones.size(), 1u);
    EXPECT_EQ(zones[0], "");

    const auto truth = eval::read_truth(dir.path() / "z.csv");
    const auto& a = truth.at("a");
    EXPECT_EQ(a.zone_at(1'500'000'000), "outdoor");
    EXPECT_EQ(a.zone_at(2'000'000'000), "2-walls");
    EXPECT_EQ(a.zone_at(3'000'000'000), eval::kUnknownZone);
    const auto p = a.at(2'500'000'000);
    ASSERT_TRUE(p.has_value());
    EXPECT_NEAR(p->x(), 10.0, 1e-12);
    EXPECT_NEAR(p->y(), 10.0, 1e-12);
    EXPECT_FALSE(a.at(999'999'999).has_value());
    const auto grid = eval::epoch_grid(truth, 1'000'000'000);
    ASSERT_EQ(grid.size(), 3u);
    EXPECT_EQ(grid[1].zone, "2-walls");
}

TEST(EvalErrors, MissingTruthNamesTheFile) {
    test::EvalTempDir dir;
    drivers::replay::Manifest m;
    drivers::replay::write_manifest(dir.path(), m);
    try {
        eval::evaluate_recording(dir.path(), {});
        FAIL() << "no error";
    } catch (const std::runtime_error& e) {
        EXPECT_NE(std::string(e.what()).find("recording.json"), std::string::npos) << e.what();
    }
}

}  // namespace
}  // namespace seampos
