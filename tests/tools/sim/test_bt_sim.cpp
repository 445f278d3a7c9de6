// The Bluetooth simulator end to end: the [bt] table, a World-driven scenario
// written as bt.btsnoop, decoded back by our reader, by btmon and by tshark.
#include <gtest/gtest.h>

#include <cctype>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <map>
#include <regex>
#include <set>

#include "bt_tools.hpp"
#include "tools/sim/bt_hci.hpp"
#include "tools/sim/bt_sim.hpp"
#include "tools/sim/scenario.hpp"
#include "tools/sim/scenario_parse.hpp"
#include "tools/sim/world.hpp"

namespace bt = seampos::sim::bt;
namespace fs = std::filesystem;
using namespace seampos::sim;

namespace {

// A building east of the origin: thick outer wall at x = 20, thin walls at x = 30 and 40.
// "in" walks from outdoors through the 1, 2 and 3-wall zones and back; three peers stand outside.
constexpr const char* kScenario = R"(
title = "bt unit scenario"
duration_s = 80
seed = 5
[[wall]]
a = [20, -50]
b = [20, 50]
type = "thick"
[[wall]]
a = [30, -50]
b = [30, 50]
type = "thin"
[[wall]]
a = [40, -50]
b = [40, 50]
type = "thin"
[[device]]
id = "in"
motion = "waypoints"
waypoints = [[0, 0], [48, 0], [0, 0]]
speed_mps = 1.5
[[device]]
id = "p1"
position = [-5, 10]
[[device]]
id = "p2"
position = [-15, -20]
[[device]]
id = "p3"
position = [5, 30]
[bt]
enabled = true
piconets = [["in", "p1", "p2", "p3"]]
)";

Scenario scenario(const std::string& extra = "") { return parse_scenario(std::string(kScenario) + extra, "<bt test>"); }

bt::Bytes read_file(const fs::path& p) {
    std::ifstream f(p, std::ios::binary);
    return bt::Bytes(std::istreambuf_iterator<char>(f), {});
}

// Every folder this binary made, removed when the tests end.
class TempDirs : public ::testing::Environment {
public:
    void TearDown() override {
        for (const auto& d : made) fs::remove_all(d);
    }
    static inline std::vector<fs::path> made;
};
const auto* const kTempDirs = ::testing::AddGlobalTestEnvironment(new TempDirs);

fs::path temp_dir(const std::string& name) {
    const fs::path d = fs::temp_directory_path() / ("seampos_bt_" + name + "_" + std::to_string(::getpid()));
    fs::remove_all(d);
    fs::create_directories(d);
    TempDirs::made.push_back(d);
    return d;
}

// Writes every device; returns the folder.
fs::path write_all(const Scenario& s, const std::string& name, std::uint64_t seed = 5,
                   ErrorModel model = ErrorModel::Thesis) {
    const World world(s, seed);
    BtSimulator sim(world, model);
    const fs::path dir = temp_dir(name);
    for (std::size_t i = 0; i < world.device_count(); ++i) {
        const auto written = sim.write_device(i, dir / world.device(i).id);
        EXPECT_EQ(written.size(), 1u);
        if (!written.empty()) {
            EXPECT_EQ(written[0].bytes, fs::file_size(dir / world.device(i).id / "bt.btsnoop"));
        }
    }
    return dir;
}

bool tools_required() {
    const char* ci = std::getenv("CI");
    return ci != nullptr && std::string(ci) == "true";
}

#define REQUIRE_TOOL(tool)                                                     \
    do {                                                                       \
        if (!seampos::sim::test::have_tool(tool)) {                            \
            if (tools_required()) FAIL() << tool << " is required when CI=true"; \
            GTEST_SKIP() << tool << " not installed (Debian: apt install " << (std::string(tool) == "btmon" ? "bluez" : "tshark") << ")"; \
        }                                                                      \
    } while (0)

TEST(BtSpecParse, DefaultsAndValues) {
    const Scenario plain = scenario();
    EXPECT_TRUE(plain.bt.enabled);
    EXPECT_TRUE(plain.bt.smsr);
    EXPECT_EQ(plain.bt.poll_interval_slots, 1000);
    EXPECT_DOUBLE_EQ(plain.bt.tx_power_dbm, 20.0);
    ASSERT_EQ(plain.bt.piconets.size(), 1u);
    EXPECT_EQ(plain.bt.piconets[0][0], "in");
    const toml::table t = toml::parse("smsr = false\npoll_interval_slots = 200\nrealistic_ranging = \"rssi\"\ncs_sigma_m = 0.2\n");
    const BtSpec s = parse_bt_spec(&t, "x.toml");
    EXPECT_FALSE(s.smsr);
    EXPECT_EQ(s.poll_interval_slots, 200);
    EXPECT_EQ(s.realistic_ranging, "rssi");
    EXPECT_DOUBLE_EQ(s.cs_sigma_m, 0.2);
    EXPECT_FALSE(parse_bt_spec(nullptr, "x").enabled);
}

TEST(BtSpecParse, RejectsUnknownKeysAndBadPiconets) {
    auto message = [](const std::string& text) {
        const toml::table t = toml::parse(text);
        try {
            parse_bt_spec(&t, "x.toml");
        } catch (const ScenarioError& e) {
            return std::string(e.what());
        }
        return std::string("no error");
    };
    EXPECT_EQ(message("poll_slots = 3"), "x.toml: bt.poll_slots: unknown key");
    EXPECT_NE(message("piconets = [[\"a\"]]").find("2 to 8"), std::string::npos);
    EXPECT_NE(message("piconets = [[\"a\", \"b\"], [\"b\", \"c\"]]").find("more than one piconet"), std::string::npos);
    EXPECT_NE(message("realistic_ranging = \"uwb\"").find("bt.realistic_ranging"), std::string::npos);
    EXPECT_NE(message("poll_interval_slots = 10").find("out of range"), std::string::npos);
}

TEST(BtSim, WritesDecodableEventsThatFollowTheWalk) {
    const fs::path dir = write_all(scenario(), "walk");
    const auto records = bt::parse_btsnoop(read_file(dir / "in" / "bt.btsnoop"));
    ASSERT_TRUE(records);
    std::map<std::uint8_t, int> events;
    std::int64_t last_ts = 0;
    std::set<std::string> peers_ranged;
    for (const auto& r : *records) {
        EXPECT_GE(r.timestamp_us, last_ts);
        last_ts = r.timestamp_us;
        if (r.data[0] != bt::kH4Event) continue;
        ++events[r.data[1]];
        if (r.data[1] == bt::kEvtVendor) {
            const auto rep = bt::parse_ranging_report(r.data.data() + 3, r.data.size() - 3);
            ASSERT_TRUE(rep);
            peers_ranged.insert(seampos::hal::to_string(rep->peer));
        }
    }
    EXPECT_EQ(events[bt::kEvtConnectionComplete] - events[bt::kEvtDisconnectionComplete] >= 0, true);
    EXPECT_GT(events[bt::kEvtDisconnectionComplete], 0) << "deep indoors some links must drop";
    EXPECT_GT(events[bt::kEvtRoleChange], 0);
    EXPECT_GT(events[bt::kEvtVendor], 20);
    EXPECT_EQ(peers_ranged.size(), 3u);
}

TEST(BtSim, SameSeedSameBytesOtherSeedOtherBytes) {
    const Scenario s = scenario();
    const fs::path a = write_all(s, "det_a", 5);
    const fs::path b = write_all(s, "det_b", 5);
    const fs::path c = write_all(s, "det_c", 6);
    for (const char* dev : {"in", "p1", "p2", "p3"}) {
        EXPECT_EQ(read_file(a / dev / "bt.btsnoop"), read_file(b / dev / "bt.btsnoop")) << dev;
        EXPECT_NE(read_file(a / dev / "bt.btsnoop"), read_file(c / dev / "bt.btsnoop")) << dev;
    }
}

// What a decoder must show for one of our packets: the fields we wrote, as text.
struct Expect {
    std::string header;               // btmon's first line fragment
    std::vector<std::string> fields;  // btmon field lines
    std::string tshark;               // tshark: code|handle|bd_addr|rssi|role|reason|clock|opcode
};

std::string hex(unsigned v, int width) {
    char b[16];
    std::snprintf(b, sizeof b, "0x%0*x", width, v);
    return b;
}
std::string lower(std::string s) {
    for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return s;
}
std::uint16_t u16(const bt::Bytes& d, std::size_t at) { return static_cast<std::uint16_t>(d[at] | (d[at + 1] << 8)); }
// The address as btmon prints it: upper case (hal::to_string writes lower case).
std::string addr_at(const bt::Bytes& d, std::size_t at) {
    bt::BdAddr a;
    for (std::size_t i = 0; i < 6; ++i) a.octets[5 - i] = d[at + i];
    std::string s = seampos::hal::to_string(a);
    for (char& c : s) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
    return s;
}
const char* role_name(std::uint8_t r) { return r == 0 ? "Central (0x00)" : "Peripheral (0x01)"; }

Expect command_complete(const bt::Bytes& d) {
    const std::uint16_t op = u16(d, 4);
    Expect e{"Command Complete (0x0e)", {}, "0x0e|"};
    if (op == bt::kOpReadBdAddr) {
        e.fields = {"Address: " + addr_at(d, 7)};
        e.tshark += "|" + lower(addr_at(d, 7)) + "|||||";
    } else if (op == bt::kOpReadRssi) {
        const int rssi = static_cast<std::int8_t>(d[9]);
        // btmon prints 0x99 (-103 dBm) as "invalid", a value some controllers use as a marker
        const std::string shown = rssi == -103 ? "invalid (0x99)" : std::to_string(rssi) + " dBm";
        e.fields = {"Handle: " + std::to_string(u16(d, 7)), "RSSI: " + shown};
        e.tshark += hex(u16(d, 7), 4) + "||" + std::to_string(rssi) + "||||";
    } else if (op == bt::kOpReadClock) {
        const unsigned clock = d[9] | (d[10] << 8) | (d[11] << 16) | (static_cast<unsigned>(d[12]) << 24);
        e.fields = {"Handle: " + std::to_string(u16(d, 7)), "Clock: " + hex(clock, 8)};
        e.tshark += hex(u16(d, 7), 4) + "|||||" + hex(clock, 8) + "|";
    } else if (op == bt::kOpRoleDiscovery) {
        e.fields = {"Handle: " + std::to_string(u16(d, 7)), std::string("Role: ") + role_name(d[9])};
        e.tshark += hex(u16(d, 7), 4) + "||||||";
    }
    return e;
}

Expect expect_for(const bt::Bytes& d) {
    if (d[0] == bt::kH4Command) {
        return {"HCI Command", {}, "|||||||" + hex(u16(d, 1), 4)};
    }
    switch (d[1]) {
        case bt::kEvtConnectionComplete:
            return {"Connect Complete (0x03)", {"Handle: " + std::to_string(u16(d, 4)), "Address: " + addr_at(d, 6)},
                    "0x03|" + hex(u16(d, 4), 4) + "|" + lower(addr_at(d, 6)) + "|||||"};
        case bt::kEvtDisconnectionComplete:
            return {"Disconnect Complete (0x05)",
                    {"Handle: " + std::to_string(u16(d, 4)), "Reason: Connection Timeout (0x08)"},
                    "0x05|" + hex(u16(d, 4), 4) + "||||0x08||"};
        case bt::kEvtRoleChange:
            return {"Role Change (0x12)", {"Address: " + addr_at(d, 4), std::string("Role: ") + role_name(d[10])},
                    "0x12||" + lower(addr_at(d, 4)) + "||" + hex(d[10], 2) + "|||"};
        case bt::kEvtCommandComplete: return command_complete(d);
        default: return {"Vendor (0xff) plen 56", {"53 01 " + [&] {
                                                       char b[32];
                                                       std::snprintf(b, sizeof b, "%02x %02x %02x %02x %02x %02x", d[5], d[6],
                                                                     d[7], d[8], d[9], d[10]);
                                                       return std::string(b);
                                                   }()},
                         "0xff|||||||"};
    }
}

// btmon's output split into one block per packet ("< ..." or "> ..." starts a block).
std::vector<std::string> btmon_blocks(const std::string& text) {
    std::vector<std::string> blocks;
    std::size_t at = 0;
    while (at < text.size()) {
        std::size_t eol = text.find('\n', at);
        if (eol == std::string::npos) eol = text.size();
        const std::string line = text.substr(at, eol - at);
        if (line.rfind("< ", 0) == 0 || line.rfind("> ", 0) == 0) blocks.emplace_back();
        if (!blocks.empty()) blocks.back() += line + "\n";
        at = eol + 1;
    }
    return blocks;
}

std::vector<bt::BtsnoopRecord> records_of(const fs::path& file) {
    auto r = bt::parse_btsnoop(read_file(file));
    EXPECT_TRUE(r);
    return r.value_or(std::vector<bt::BtsnoopRecord>{});
}

TEST(BtSim, BtmonDecodesEveryPacketWithTheFieldsWeWrote) {
    REQUIRE_TOOL("btmon");
    const fs::path dir = write_all(scenario(), "btmon");
    for (const char* dev : {"in", "p2"}) {
        const fs::path file = dir / dev / "bt.btsnoop";
        const auto out = seampos::sim::test::run_capture("btmon -r '" + file.string() + "' 2>&1");
        ASSERT_TRUE(out);
        const auto records = records_of(file);
        const auto blocks = btmon_blocks(*out);
        ASSERT_EQ(blocks.size(), records.size()) << dev;
        std::map<std::string, int> seen;
        for (std::size_t i = 0; i < records.size(); ++i) {
            const Expect e = expect_for(records[i].data);
            EXPECT_NE(blocks[i].find(e.header), std::string::npos) << blocks[i];
            for (const auto& f : e.fields) EXPECT_NE(blocks[i].find(f), std::string::npos) << f << " in\n" << blocks[i];
            ++seen[e.header];
        }
        EXPECT_GT(seen["Connect Complete (0x03)"], 0);
        EXPECT_GT(seen["Role Change (0x12)"], 0);
        EXPECT_GT(seen["Vendor (0xff) plen 56"], 0);
    }
}

TEST(BtSim, TsharkDecodesFieldsAndMonotonicTimes) {
    REQUIRE_TOOL("tshark");
    const fs::path dir = write_all(scenario(), "tshark");
    const fs::path file = dir / "in" / "bt.btsnoop";
    const auto out = seampos::sim::test::run_capture(
        "tshark -r '" + file.string() +
        "' -T fields -E separator='|' -e frame.time_epoch -e bthci_evt.code -e bthci_evt.connection_handle"
        " -e bthci_evt.bd_addr -e bthci_evt.rssi -e bthci_evt.role -e bthci_evt.reason -e bthci_evt.clock"
        " -e bthci_cmd.opcode 2>/dev/null");
    ASSERT_TRUE(out);
    const auto records = records_of(file);
    std::vector<std::string> lines;
    for (std::size_t at = 0, eol; at < out->size(); at = eol + 1) {
        eol = out->find('\n', at);
        if (eol == std::string::npos) eol = out->size();
        lines.push_back(out->substr(at, eol - at));
    }
    ASSERT_EQ(lines.size(), records.size());
    for (std::size_t i = 0; i < records.size(); ++i) {
        const std::size_t bar = lines[i].find('|');
        // frame time = btsnoop time - the 1970 offset = CLOCK_MONOTONIC, in µs
        const auto us = bt::mono_ns_from_btsnoop_us(records[i].timestamp_us) / 1000;
        char want_time[40];
        std::snprintf(want_time, sizeof want_time, "%lld.%06lld000", static_cast<long long>(us / 1'000'000),
                      static_cast<long long>(us % 1'000'000));
        EXPECT_EQ(lines[i].substr(0, bar), want_time);
        EXPECT_EQ(lines[i].substr(bar + 1), expect_for(records[i].data).tshark) << i;
    }
}

TEST(BtSim, DisabledWritesNothing) {
    const Scenario s = parse_scenario(std::string(kScenario).substr(0, std::string(kScenario).find("[bt]")), "<t>");
    const World world(s, 5);
    BtSimulator sim(world, ErrorModel::Thesis);
    EXPECT_TRUE(sim.write_device(0, temp_dir("off") / "in").empty());
}

}  // namespace
