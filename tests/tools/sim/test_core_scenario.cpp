// Scenario files: strict keys with file and key in every error, base inheritance,
// device groups, and every bundled scenario loading.
#include <gtest/gtest.h>

#include <set>

#include "core_support.hpp"
#include "tools/sim/scenario.hpp"

namespace seampos::sim {
namespace {

using test::ScratchDir;

const char* kMinimal = R"(
title = "t"
duration_s = 10
[[device]]
id = "a"
position = [1.0, 2.0]
)";

std::string error_of(const std::string& text) {
    try {
        parse_scenario(text, "x.toml");
    } catch (const ScenarioError& e) {
        return e.what();
    }
    return "";
}

TEST(ScenarioParse, MinimalHasDefaults) {
    const Scenario s = parse_scenario(kMinimal, "dir/minimal.toml");
    EXPECT_EQ(s.name, "minimal");
    ASSERT_EQ(s.devices.size(), 1U);
    EXPECT_EQ(s.devices[0].motion.kind, Motion::Kind::Static);
    EXPECT_DOUBLE_EQ(s.devices[0].motion.waypoints_m[0].y(), 2.0);
    EXPECT_EQ(s.devices[0].bd_addr, "00:5E:A0:00:00:01");
    EXPECT_EQ(s.devices[0].wifi_mac, "02:5E:A0:02:00:01");
    EXPECT_FALSE(s.devices[0].clock_drift_set);
    EXPECT_TRUE(s.gnss.zones.contains("outdoor"));
    EXPECT_EQ(s.utc_start_ns, 1'428'912'000'000'000'000);
}

TEST(ScenarioParse, UnknownKeysNameFileAndKey) {
    EXPECT_EQ(error_of("bogus = 1\n" + std::string(kMinimal)), "x.toml: bogus: unknown key");
    EXPECT_EQ(error_of(std::string(kMinimal) + "speed = 1\n"), "x.toml: device[0].speed: unknown key");
    EXPECT_EQ(error_of(std::string(kMinimal) + "[gnss]\nrate = 1\n"), "x.toml: gnss.rate: unknown key");
    EXPECT_EQ(error_of(std::string(kMinimal) + "[gnss.zone.outdoor]\nsigma = 1\n"),
              "x.toml: gnss.zone.outdoor.sigma: unknown key");
    EXPECT_EQ(error_of(std::string(kMinimal) + "[[zone]]\nname='z'\npolygon=[[0,0],[1,0],[1,1]]\ncolor=1\n"),
              "x.toml: zone[0].color: unknown key");
}

TEST(ScenarioParse, BadValuesNameTheKey) {
    EXPECT_NE(error_of("duration_s = 'long'\n").find("x.toml: duration_s: expected a number"), std::string::npos);
    EXPECT_NE(error_of("duration_s = -5\n").find("x.toml: duration_s: out of range"), std::string::npos);
    EXPECT_NE(error_of("[[device]]\nid='a'\nmotion='fly'\nposition=[0,0]\n").find("device[0].motion"), std::string::npos);
    EXPECT_NE(error_of("[[device]]\nid='a'\nmotion='waypoints'\n").find("device[0].waypoints: required"),
              std::string::npos);
    EXPECT_NE(error_of("[[device]]\nid='a b'\nposition=[0,0]\n").find("device id 'a b'"), std::string::npos);
    EXPECT_NE(error_of(std::string(kMinimal) + "[[device]]\nid='a'\nposition=[0,0]\n").find("used twice"),
              std::string::npos);
    EXPECT_NE(error_of("[[ap]]\nbssid='zz'\nposition=[0,0,0]\n").find("ap[0].bssid"), std::string::npos);
    EXPECT_NE(error_of("[[wall]]\na=[0,0]\nb=[1,0]\ntype='glass'\n").find("wall[0].type"), std::string::npos);
    EXPECT_NE(error_of("[gnss.zone.cellar]\navailable=false\n").find("gnss.zone.cellar: no [[zone]]"),
              std::string::npos);
    EXPECT_NE(error_of("utc_start = 'yesterday'\n").find("utc_start"), std::string::npos);
    EXPECT_NE(error_of("title = \n").find("x.toml:1"), std::string::npos);  // TOML syntax: file:line
}

TEST(ScenarioParse, UtcStartStringOrDateTime) {
    const auto a = parse_scenario("utc_start = 2020-01-01T00:00:01.5+01:00\n", "a.toml");
    const auto b = parse_scenario("utc_start = \"2019-12-31T23:00:01.5Z\"\n", "b.toml");
    EXPECT_EQ(a.utc_start_ns, b.utc_start_ns);
    EXPECT_EQ(a.utc_start_ns, 1'577'833'201'500'000'000);  // 2019-12-31T23:00:01.5Z
}

TEST(ScenarioParse, DeviceGroupsExpand) {
    const auto s = parse_scenario(R"(
[[device]]
id = "m"
position = [0, 0]
[[device_group]]
prefix = "g"
count = 3
first_index = 4
motion = "waypoints"
waypoints = [[0, 0], [10, 0]]
offset_step = [0, 5]
start_s_step = 2
sources = ["gnss", "bt"]
)", "g.toml");
    ASSERT_EQ(s.devices.size(), 4U);
    EXPECT_EQ(s.devices[1].id, "g4");
    EXPECT_EQ(s.devices[3].id, "g6");
    EXPECT_DOUBLE_EQ(s.devices[3].motion.waypoints_m[1].y(), 10.0);
    EXPECT_DOUBLE_EQ(s.devices[3].motion.start_s, 4.0);
    EXPECT_TRUE(s.devices[2].has_bt);
    EXPECT_FALSE(s.devices[2].has_wifi);
    std::set<std::string> addrs;
    for (const auto& d : s.devices) addrs.insert(d.bd_addr);
    EXPECT_EQ(addrs.size(), 4U);
}

TEST(ScenarioBase, DeepMergeOverridesKeyByKey) {
    ScratchDir dir;
    dir.write("parent.toml", R"(
title = "parent"
duration_s = 100
seed = 7
[origin]
lat_deg = 10.0
lon_deg = 20.0
h_m = 5.0
[[device]]
id = "a"
position = [0, 0]
[[device]]
id = "b"
position = [1, 0]
[gnss.zone.outdoor]
uere_m = 1.5
tau_s = 30.0
)");
    const auto child = dir.write("child.toml", R"(
base = "parent"
title = "child"
[origin]
h_m = 99.0
[[device]]
id = "c"
position = [2, 0]
[gnss.zone.outdoor]
uere_m = 3.0
)");
    const Scenario s = load_scenario(child);
    EXPECT_EQ(s.name, "child");
    EXPECT_EQ(s.title, "child");
    EXPECT_EQ(s.seed, 7U);
    EXPECT_DOUBLE_EQ(s.duration_s, 100.0);
    EXPECT_DOUBLE_EQ(s.origin.lat_deg, 10.0);  // kept from the base
    EXPECT_DOUBLE_EQ(s.origin.h_m, 99.0);      // overridden
    ASSERT_EQ(s.devices.size(), 1U);           // arrays of tables replace wholesale
    EXPECT_EQ(s.devices[0].id, "c");
    EXPECT_DOUBLE_EQ(s.gnss.zones.at("outdoor").uere_m, 3.0);
    EXPECT_DOUBLE_EQ(s.gnss.zones.at("outdoor").tau_s, 30.0);
    EXPECT_EQ(s.toml_text.find("base"), std::string::npos);
    // The merged text parses back to the same scenario.
    const Scenario again = parse_scenario(s.toml_text, "again.toml");
    EXPECT_DOUBLE_EQ(again.origin.h_m, 99.0);
    EXPECT_EQ(again.devices[0].id, "c");
}

TEST(ScenarioBase, LoopsAndMissingBasesAreErrors) {
    ScratchDir dir;
    const auto a = dir.write("a.toml", "base = \"b\"\n");
    dir.write("b.toml", "base = \"a\"\n");
    EXPECT_THROW(load_scenario(a), ScenarioError);
    const auto c = dir.write("c.toml", "base = \"nothere\"\n");
    try {
        load_scenario(c);
        FAIL();
    } catch (const ScenarioError& e) {
        EXPECT_NE(std::string(e.what()).find("base"), std::string::npos);
    }
}

TEST(ScenarioBundled, EveryFileLoadsAndSaysWhatItReproduces) {
    std::size_t count = 0;
    for (const auto& e : std::filesystem::directory_iterator(test::bundled_scenarios())) {
        if (e.path().extension() != ".toml") continue;
        SCOPED_TRACE(e.path().string());
        const Scenario s = load_scenario(e.path());
        ++count;
        EXPECT_EQ(s.name, e.path().stem().string());
        EXPECT_FALSE(s.title.empty());
        EXPECT_FALSE(s.reproduces.empty());
        EXPECT_FALSE(s.notes.empty());
        EXPECT_FALSE(s.devices.empty());
        if (s.name != "gnss-open-sky" && s.name.rfind("bench-", 0) != 0) {  // benchmarks reproduce nothing
            EXPECT_FALSE(s.thesis.empty());
        }
    }
    EXPECT_GE(count, 15U);
}

TEST(ScenarioBundled, ThesisSetupsAsTheBriefSays) {
    const auto dir = test::bundled_scenarios();
    const Scenario sils20 = load_scenario(dir / "sils-20-piconets.toml");
    EXPECT_EQ(sils20.devices.size(), 160U);
    ASSERT_EQ(sils20.bt.piconets.size(), 20U);
    std::set<std::string> members;
    for (const auto& p : sils20.bt.piconets) {
        EXPECT_EQ(p.size(), 8U);
        members.insert(p.begin(), p.end());
    }
    EXPECT_EQ(members.size(), 160U);  // every phone in exactly one piconet
    const Scenario s352 = load_scenario(dir / "sec3-5-2-dwc-gnss.toml");
    ASSERT_EQ(s352.aps.size(), 4U);
    for (std::size_t i = 0; i < 4; ++i) EXPECT_DOUBLE_EQ(s352.aps[i].clock_offset_ppm, 3.0 * static_cast<double>(i + 1));
    const Scenario net = load_scenario(dir / "sec3-5-2-static-network.toml");
    EXPECT_EQ(net.aps.size(), 4U);  // inherited
    EXPECT_NE(net.thesis.front().value, s352.thesis.front().value);
}

TEST(ScenarioSearch, FindsByNameAndLists) {
    EXPECT_EQ(find_scenario("gnss-open-sky").filename(), "gnss-open-sky.toml");
    EXPECT_THROW(find_scenario("no-such-scenario"), ScenarioError);
    const auto list = list_scenarios();
    const auto it = std::find_if(list.begin(), list.end(), [](const auto& l) { return l.name == "unils"; });
    ASSERT_NE(it, list.end());
    EXPECT_NE(it->reproduces.find("5.5"), std::string::npos);
    EXPECT_TRUE(std::is_sorted(list.begin(), list.end(), [](const auto& a, const auto& b) { return a.name < b.name; }));
}

TEST(ErrorModelName, RoundTrips) {
    EXPECT_STREQ(to_string(ErrorModel::Thesis), "thesis");
    EXPECT_STREQ(to_string(ErrorModel::Realistic), "realistic");
}

}  // namespace
}  // namespace seampos::sim
