// gpsd's own Debian clients read seamposd's TCP listener unmodified.
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>

#include "harness.hpp"

using namespace seampos::test;
using namespace std::chrono_literals;

namespace {

std::string run(const std::string& cmd) {
    std::string out;
    FILE* p = ::popen(cmd.c_str(), "r");
    if (p == nullptr) return out;
    char buf[4096];
    while (std::size_t n = std::fread(buf, 1, sizeof buf, p)) out.append(buf, n);
    ::pclose(p);
    return out;
}

// Starts seamposd on a recording with a loopback TCP port; returns the port.
int start(TempDir& tmp, std::optional<DaemonProcess>& d, const SyntheticRecording& rec) {
    const auto sock = tmp.path / "s.sock";
    d.emplace(std::vector<std::string>{"--socket", sock.string(), "--tcp", "127.0.0.1:0",
                                       "--replay", rec.dir.string(), "--fast", "--wait-client"},
              tmp.path / "log");
    Client u = Client::connect_unix(sock);
    if (u.fd() < 0 || !u.read_line(5s) || !u.send("?STATUS;")) return -1;
    const auto status = u.read_json(5s);
    return status ? tcp_port_from_status(*status) : -1;
}

}  // namespace

TEST(GpsdClients, GpspipeReadsTpv) {
    if (!std::filesystem::exists("/usr/bin/gpspipe")) GTEST_SKIP() << "gpspipe not installed";
    TempDir tmp;
    const auto rec = make_recording(tmp.path / "rec", 30, 0.5, 5);
    std::optional<DaemonProcess> d;
    const int port = start(tmp, d, rec);
    ASSERT_GT(port, 0) << d->log();
    const std::string out = run("timeout 20 /usr/bin/gpspipe -w -n 20 127.0.0.1:" + std::to_string(port));
    std::size_t tpv = 0;
    std::size_t clock = 0;
    std::istringstream lines(out);
    for (std::string line; std::getline(lines, line);) {
        const auto j = nlohmann::json::parse(line, nullptr, false);
        if (!j.is_discarded() && j.value("class", "") == "CLOCK") ++clock;
        if (j.is_discarded() || j.value("class", "") != "TPV") continue;
        ++tpv;
        EXPECT_NEAR(j["lat"].get<double>(), rec.lat0_deg, 0.01);
        EXPECT_NEAR(j["lon"].get<double>(), rec.lon0_deg, 0.01);
        EXPECT_TRUE(rec.truth_by_time.count(j["time"].get<std::string>())) << line;
    }
    // 20 lines: VERSION, DEVICES, WATCH, then per epoch a TPV and (once the
    // device clock is mapped from the NMEA times) a CLOCK.
    EXPECT_GE(tpv, 8u) << out;
    EXPECT_GE(clock, 6u) << out;
    EXPECT_EQ(d->wait(15s), 0) << d->log();
}

TEST(GpsdClients, PythonGpsModuleReadsEveryTpv) {
    if (!std::filesystem::exists("/usr/lib/python3/dist-packages/gps/__init__.py")) {
        GTEST_SKIP() << "python3-gps not installed";
    }
    TempDir tmp;
    const auto rec = make_recording(tmp.path / "rec", 40, 0.5, 9);
    std::optional<DaemonProcess> d;
    const int port = start(tmp, d, rec);
    ASSERT_GT(port, 0) << d->log();
    const auto script = tmp.path / "client.py";
    std::ofstream(script) << R"(import sys, gps
s = gps.gps(host="127.0.0.1", port=sys.argv[1], mode=gps.WATCH_ENABLE | gps.WATCH_JSON)
n = 0
for r in s:
    if r["class"] == "TPV":
        n += 1
        print("TPV %s %.9f %.9f %.3f %s" % (r.time, r.lat, r.lon, r.eph, r.get("source")))
print("COUNT", n)
)";
    // Debian's gps module belongs to /usr/bin/python3, not whatever python3 is first on PATH.
    const std::string out = run("timeout 20 /usr/bin/python3 " + script.string() + " " +
                                std::to_string(port) + " 2>&1");
    EXPECT_NE(out.find("COUNT " + std::to_string(rec.epochs)), std::string::npos) << out << d->log();
    EXPECT_NE(out.find(" gnss"), std::string::npos) << out;
    EXPECT_EQ(d->wait(15s), 0) << d->log();
}
