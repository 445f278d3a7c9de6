// seamposd's WiFi chain end to end: a simulated Table 4-1 recording (one phone
// walking round four APs) replayed through the real binary, the AP map read
// with ?APMAP over the real Unix socket, persisted across a restart and
// across a kill -9.
// GCC 12 reports a false -Wnull-dereference inside nlohmann::json::value()
// inlined into the STATUS loop below; it is not in our code.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wnull-dereference"
#endif
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cmath>
#include <csignal>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>
#include <thread>

#include "daemon/apmap/ap_map_store.hpp"
#include "harness.hpp"

using namespace seampos::test;
using namespace std::chrono_literals;
using nlohmann::json;

namespace {

// The scenario's origin (scenarios/table4-1-single-gnss.toml), given to the
// daemon so its ENU frame is the recording's and aps.csv compares directly.
constexpr const char* kOrigin = "origin = { lat_deg = 51.999, lon_deg = -0.987, h_m = 146.0 }";
// A Table 4-1 solve is within a few metres (thesis: 0.9-12 m mean); this only
// catches a map that is wrong, not one that is a little off.
constexpr double kLooseDistanceM = 25.0;

struct TruthAp {
    double east_m = 0.0, north_m = 0.0;
};

// Lower-case bssid → truth, from the simulator's aps.csv.
std::map<std::string, TruthAp> read_aps_csv(const std::filesystem::path& file) {
    std::map<std::string, TruthAp> out;
    std::ifstream in(file);
    std::string line;
    std::getline(in, line);  // header
    while (std::getline(in, line)) {
        std::stringstream s(line);
        std::string bssid, ssid, e, n;
        std::getline(s, bssid, ',');
        std::getline(s, ssid, ',');
        std::getline(s, e, ',');
        std::getline(s, n, ',');
        for (char& c : bssid) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
        out[bssid] = {std::stod(e), std::stod(n)};
    }
    return out;
}

// One simulated recording for the whole suite (simulating is the slow part).
class DaemonWifi : public ::testing::Test {
protected:
    static void SetUpTestSuite() {
        sim_dir_ = new TempDir();
        const auto scenarios = std::filesystem::path(SEAMPOS_SOURCE_DIR) / "scenarios";
        std::filesystem::copy_file(scenarios / "table4-1-single-gnss.toml",
                                   sim_dir_->path / "table4-1-single-gnss.toml");
        // Two sides of the square: an L of references around all four APs.
        std::ofstream(sim_dir_->path / "short.toml") << "base = \"table4-1-single-gnss\"\nduration_s = 170\n";
        const std::string cmd = std::string(SEAMPOS_TOOL_PATH) + " sim --scenario " +
                                (sim_dir_->path / "short.toml").string() + " --out " +
                                (sim_dir_->path / "rec").string() + " > " +
                                (sim_dir_->path / "sim.log").string() + " 2>&1";
        sim_status_ = std::system(cmd.c_str());
    }
    static void TearDownTestSuite() {
        delete sim_dir_;
        sim_dir_ = nullptr;
    }
    void SetUp() override {
        ASSERT_EQ(sim_status_, 0) << "seampos sim failed; see " << (sim_dir_->path / "sim.log");
    }
    static std::filesystem::path recording() { return sim_dir_->path / "rec"; }

    std::filesystem::path write_config(const std::filesystem::path& ap_map) const {
        const auto file = tmp_.path / "seampos.toml";
        std::ofstream(file) << "[daemon]\nap_map = \"" << ap_map.string() << "\"\n[engine]\n" << kOrigin << "\n";
        return file;
    }

    static TempDir* sim_dir_;
    static int sim_status_;
    TempDir tmp_;
};

TempDir* DaemonWifi::sim_dir_ = nullptr;
int DaemonWifi::sim_status_ = -1;

std::optional<json> request(Client& c, const std::string& req, const std::string& cls) {
    if (!c.send(req)) return std::nullopt;
    while (auto j = c.read_json(5s)) {
        if (j->value("class", "") == cls) return j;
    }
    return std::nullopt;
}

// Polls STATUS until the replay source has finished.
std::optional<json> wait_replay_finished(Client& c, std::chrono::seconds timeout) {
    const auto end = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < end) {
        const auto st = request(c, "?STATUS;", "STATUS");
        if (!st) return std::nullopt;
        for (const auto& s : (*st)["sources"]) {
            if (s.value("name", "").rfind("replay", 0) == 0 && s.value("finished", false)) return st;
        }
        std::this_thread::sleep_for(50ms);
    }
    return std::nullopt;
}

void expect_finite_ap(const json& ap) {
    ASSERT_TRUE(ap.contains("position")) << ap.dump();
    for (const char* k : {"east_m", "north_m", "up_m", "lat", "lon", "altHAE"}) {
        ASSERT_TRUE(ap["position"][k].is_number()) << k << " " << ap.dump();
        EXPECT_TRUE(std::isfinite(ap["position"][k].get<double>())) << k;
    }
    for (const auto& row : ap["position"]["cov_enu_m2"]) {
        for (const auto& v : row) EXPECT_TRUE(std::isfinite(v.get<double>()));
    }
    EXPECT_TRUE(std::isfinite(ap["hdop"].get<double>()));
}

}  // namespace

// First run: the replay locates the four APs, ?APMAP lists them near the
// truth; SIGTERM commits. Second run on the same map, before any beacon: the
// same four APs are back, from the store, and were handed to the engine.
TEST_F(DaemonWifi, ApMapOnTheSocketSurvivesARestart) {
    const auto truth = read_aps_csv(recording() / "aps.csv");
    ASSERT_EQ(truth.size(), 4u);
    const auto ap_map = tmp_.path / "state" / "apmap.sqlite";
    const auto config = write_config(ap_map);
    const auto socket = tmp_.path / "s.sock";
    json first;
    int located = 0;
    {
        DaemonProcess d({"--config", config.string(), "--socket", socket.string(), "--replay",
                         recording().string(), "--fast"},
                        tmp_.path / "run1.log");
        Client c = Client::connect_unix(socket);
        ASSERT_GE(c.fd(), 0) << d.log();
        const auto st = wait_replay_finished(c, 25s);
        ASSERT_TRUE(st.has_value()) << d.log();
        EXPECT_GT((*st)["wifi"]["beacons"].get<std::uint64_t>(), 1000u) << st->dump();
        EXPECT_EQ((*st)["ap_map"]["state"], "open") << st->dump();
        const auto m = request(c, "?APMAP;", "APMAP");
        ASSERT_TRUE(m.has_value()) << d.log();
        first = *m;
        ASSERT_EQ(first["aps"].size(), 4u) << first.dump() << "\n" << st->dump();
        for (const auto& ap : first["aps"]) {
            if (!ap.contains("position")) continue;  // heard and synced, not located yet
            ++located;
            expect_finite_ap(ap);
            const auto it = truth.find(ap["bssid"].get<std::string>());
            ASSERT_NE(it, truth.end()) << ap.dump();
            const double de = ap["position"]["east_m"].get<double>() - it->second.east_m;
            const double dn = ap["position"]["north_m"].get<double>() - it->second.north_m;
            const auto& cov = ap["position"]["cov_enu_m2"];
            const double sigma = std::sqrt(cov[0][0].get<double>() + cov[1][1].get<double>());
            // Near the truth, or honest about not being near it.
            EXPECT_LT(std::hypot(de, dn), std::max(kLooseDistanceM, 4.0 * sigma)) << ap.dump();
        }
        EXPECT_GE(located, 2) << first.dump();  // an L-shaped walk locates most of them
        // Arguments are an error like for every other argument-less request.
        const auto e = request(c, "?APMAP={\"x\":1};", "ERROR");
        ASSERT_TRUE(e.has_value());
        EXPECT_NE((*e)["message"].get<std::string>().find("APMAP"), std::string::npos);
        d.signal(SIGTERM);
        ASSERT_EQ(d.wait(10s), 0) << d.log();
    }
    // Second run: the replay waits for a watcher that never comes, so no beacon arrives.
    DaemonProcess d({"--config", config.string(), "--socket", socket.string(), "--replay",
                     recording().string(), "--wait-client"},
                    tmp_.path / "run2.log");
    Client c = Client::connect_unix(socket);
    ASSERT_GE(c.fd(), 0) << d.log();
    const auto st = request(c, "?STATUS;", "STATUS");
    ASSERT_TRUE(st.has_value());
    EXPECT_EQ((*st)["wifi"]["beacons"], 0);
    EXPECT_EQ((*st)["ap_map"]["entries"], 4) << st->dump();
    EXPECT_EQ((*st)["ap_map"]["counters"]["given_to_engine"], located) << st->dump();
    const auto again = request(c, "?APMAP;", "APMAP");
    ASSERT_TRUE(again.has_value());
    ASSERT_EQ((*again)["aps"].size(), 4u) << again->dump();
    for (std::size_t i = 0; i < 4; ++i) {
        const auto& a = first["aps"][i];
        const auto& b = (*again)["aps"][i];
        EXPECT_EQ(a["bssid"], b["bssid"]);
        ASSERT_EQ(a.contains("position"), b.contains("position"));
        if (!a.contains("position")) continue;
        EXPECT_NEAR(a["position"]["lat"].get<double>(), b["position"]["lat"].get<double>(), 1e-12);
        EXPECT_NEAR(a["position"]["east_m"].get<double>(), b["position"]["east_m"].get<double>(), 1e-9);
        EXPECT_GT(b["revision"].get<std::uint64_t>(), 0u);  // it came from the store
    }
    d.signal(SIGTERM);
    EXPECT_EQ(d.wait(10s), 0) << d.log();
}

// kill -9 while the replay runs (and commits every second): what STATUS said
// was committed is all in the file when it is opened again, nothing set aside.
TEST_F(DaemonWifi, KillNineLosesNoCommittedEntry) {
    const auto ap_map = tmp_.path / "apmap.sqlite";
    const auto config = write_config(ap_map);
    const auto socket = tmp_.path / "s.sock";
    std::uint64_t committed_entries = 0;
    std::uint64_t committed_revision = 0;
    {
        // 170 recorded seconds at 40x: about 4 s of replay, several commits.
        DaemonProcess d({"--config", config.string(), "--socket", socket.string(), "--replay",
                         recording().string(), "--rate", "40"},
                        tmp_.path / "run.log");
        Client c = Client::connect_unix(socket);
        ASSERT_GE(c.fd(), 0) << d.log();
        const auto end = std::chrono::steady_clock::now() + 20s;
        while (std::chrono::steady_clock::now() < end) {
            const auto st = request(c, "?STATUS;", "STATUS");
            ASSERT_TRUE(st.has_value()) << d.log();
            committed_entries = (*st)["ap_map"]["entries"].get<std::uint64_t>();
            committed_revision = (*st)["ap_map"]["last_revision"].get<std::uint64_t>();
            // Kill once the map has been rewritten a few times, mid-run.
            if (committed_entries >= 4 && committed_revision >= 12) break;
            std::this_thread::sleep_for(100ms);
        }
        d.signal(SIGKILL);
        ASSERT_EQ(d.wait(5s), 128 + SIGKILL);
    }
    ASSERT_GE(committed_entries, 4u) << "the daemon committed too little before the kill";
    seampos::daemon::ApMapStore store(ap_map);
    ASSERT_TRUE(store.is_open()) << store.last_error();
    EXPECT_FALSE(store.set_aside_path().has_value());
    EXPECT_GE(store.entries().size(), committed_entries);
    EXPECT_GE(store.last_revision(), committed_revision);
    EXPECT_EQ(store.counters().bad_rows, 0u);
    for (const auto& e : store.entries()) {
        EXPECT_FALSE(seampos::daemon::validate_entry(e).has_value());
    }
}
