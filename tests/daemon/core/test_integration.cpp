// seamposd end to end: a recording replayed through the real binary, read by
// clients on the real Unix and TCP sockets.
#include <gtest/gtest.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cstring>
#include <fcntl.h>
#include <thread>

#include <cmath>
#include <csignal>
#include <algorithm>
#include <fstream>

#include "harness.hpp"

using namespace seampos::test;
using namespace std::chrono_literals;
using nlohmann::json;

namespace {

std::filesystem::path write_config(const TempDir& tmp, const SyntheticRecording& rec,
                                   const std::string& extra_daemon = "") {
    const auto file = tmp.path / "seampos.toml";
    std::ofstream(file) << "[daemon]\n" << extra_daemon << "\n[engine]\norigin = { lat_deg = "
                        << rec.lat0_deg << ", lon_deg = " << rec.lon0_deg << ", h_m = " << rec.h0_m
                        << " }\n";
    return file;
}

struct StreamCheck {
    std::size_t tpv = 0;
    double mean_nees_2d = 0.0;
    double worst_sigma = 0.0;
    std::vector<std::string> times;
};

// Reads TPVs until EOF; checks each against truth with the covariance it carries.
StreamCheck read_tpvs_to_eof(Client& c, const SyntheticRecording& rec, std::chrono::milliseconds quiet) {
    StreamCheck out;
    double nees_sum = 0.0;
    while (auto j = c.read_json(quiet)) {
        if (j->value("class", "") != "TPV") continue;
        ++out.tpv;
        out.times.push_back(j->value("time", ""));
        const auto it = rec.truth_by_time.find(j->value("time", ""));
        EXPECT_NE(it, rec.truth_by_time.end()) << j->dump();
        if (it == rec.truth_by_time.end()) continue;
        const auto& cov = (*j)["cov_enu_m2"];
        const double de = (*j)["east_m"].get<double>() - it->second.east_m;
        const double dn = (*j)["north_m"].get<double>() - it->second.north_m;
        const double du = (*j)["up_m"].get<double>() - it->second.up_m;
        const double se = std::sqrt(cov[0].get<double>());
        const double sn = std::sqrt(cov[4].get<double>());
        const double su = std::sqrt(cov[8].get<double>());
        out.worst_sigma = std::max({out.worst_sigma, std::fabs(de) / se, std::fabs(dn) / sn, std::fabs(du) / su});
        nees_sum += de * de / cov[0].get<double>() + dn * dn / cov[4].get<double>();
        EXPECT_EQ((*j)["device"], "dev0");
        EXPECT_EQ((*j)["mode"], 3);
        EXPECT_EQ((*j)["source"], "gnss");
        EXPECT_GT((*j)["eph"].get<double>(), 0.0);
    }
    if (out.tpv > 0) out.mean_nees_2d = nees_sum / static_cast<double>(out.tpv);
    return out;
}

void expect_greeting(Client& c) {
    const auto v = c.read_json(5s);
    ASSERT_TRUE(v.has_value());
    EXPECT_EQ((*v)["class"], "VERSION");
    EXPECT_TRUE((*v)["proto_major"].is_number());
}

void watch(Client& c, bool send = true) {
    if (send) {
        ASSERT_TRUE(c.send("?WATCH={\"enable\":true,\"json\":true};\n"));
    }
    const auto devices = c.read_json(5s);
    ASSERT_TRUE(devices.has_value());
    EXPECT_EQ((*devices)["class"], "DEVICES");
    EXPECT_EQ((*devices)["devices"][0]["path"], "dev0");
    const auto w = c.read_json(5s);
    ASSERT_TRUE(w.has_value());
    EXPECT_EQ((*w)["class"], "WATCH");
    EXPECT_EQ((*w)["enable"], true);
}

}  // namespace

TEST(Seamposd, WaitClientReplayOverUnixSocketMatchesTruthAndExitsZero) {
    TempDir tmp;
    const auto rec = make_recording(tmp.path / "rec", 120, 1.0, 7);
    const auto sock = tmp.path / "s.sock";
    DaemonProcess d({"--config", write_config(tmp, rec).string(), "--socket", sock.string(),
                     "--replay", rec.dir.string(), "--fast", "--wait-client"},
                    tmp.path / "log");
    Client c = Client::connect_unix(sock);
    ASSERT_GE(c.fd(), 0) << d.log();
    expect_greeting(c);
    watch(c);
    const StreamCheck s = read_tpvs_to_eof(c, rec, 10s);
    EXPECT_TRUE(c.eof());
    EXPECT_EQ(s.tpv, rec.epochs) << d.log();
    EXPECT_LT(s.worst_sigma, 5.0);
    EXPECT_LT(s.mean_nees_2d, 3.0);  // published covariance is not over-optimistic
    EXPECT_EQ(d.wait(10s), 0) << d.log();
    EXPECT_FALSE(std::filesystem::exists(sock)) << "socket file left behind";
}

TEST(Seamposd, UnixAndTcpClientsReceiveTheSameFixes) {
    TempDir tmp;
    const auto rec = make_recording(tmp.path / "rec", 60, 1.0, 11);
    const auto sock = tmp.path / "s.sock";
    DaemonProcess d({"--config", write_config(tmp, rec).string(), "--socket", sock.string(),
                     "--tcp", "127.0.0.1:0", "--replay", rec.dir.string(), "--rate", "30",
                     "--wait-client"},
                    tmp.path / "log");
    Client u = Client::connect_unix(sock);
    ASSERT_GE(u.fd(), 0) << d.log();
    expect_greeting(u);
    ASSERT_TRUE(u.send("?STATUS;"));
    const auto status = u.read_json(5s);
    ASSERT_TRUE(status.has_value());
    ASSERT_EQ((*status)["class"], "STATUS");
    const int port = tcp_port_from_status(*status);
    ASSERT_GT(port, 0) << status->dump();
    Client t = Client::connect_tcp(port);
    ASSERT_GE(t.fd(), 0);
    expect_greeting(t);
    // The TCP client's WATCH starts the replay; the Unix client's follows at once.
    ASSERT_TRUE(t.send("?WATCH={\"enable\":true,\"json\":true};\n"));
    ASSERT_TRUE(u.send("?WATCH={\"enable\":true,\"json\":true};\n"));
    watch(t, false);
    watch(u, false);
    const StreamCheck st = read_tpvs_to_eof(t, rec, 10s);
    const StreamCheck su = read_tpvs_to_eof(u, rec, 10s);
    EXPECT_EQ(st.tpv, rec.epochs) << d.log();
    // The Unix client joined a moment later: it may miss the first fix or two,
    // and from then on it gets exactly what the TCP client got.
    EXPECT_GE(su.tpv + 2, rec.epochs);
    ASSERT_LE(su.tpv, st.tpv);
    EXPECT_TRUE(std::equal(su.times.begin(), su.times.end(), st.times.end() - static_cast<long>(su.tpv)));
    EXPECT_LT(st.worst_sigma, 5.0);
    EXPECT_EQ(d.wait(10s), 0) << d.log();
}

TEST(Seamposd, StalledAndGarbageClientsDoNotDisturbAWellBehavedOne) {
    TempDir tmp;
    const std::size_t epochs = 3000;  // ~1.5 MB of TPV, far beyond the socket buffers
    const auto rec = make_recording(tmp.path / "rec", epochs, 1.0, 3);
    const auto sock = tmp.path / "s.sock";
    const auto cfg = write_config(tmp, rec,
                                  "client_stall_timeout_s = 1.0\nclient_high_water_bytes = 16384\n"
                                  "client_queue_max_bytes = 262144\n");
    DaemonProcess d({"--config", cfg.string(), "--socket", sock.string(), "--replay",
                     rec.dir.string(), "--fast", "--wait-client"},
                    tmp.path / "log");
    Client good = Client::connect_unix(sock);
    ASSERT_GE(good.fd(), 0) << d.log();
    Client stalled = Client::connect_unix(sock);
    const int small = 4096;
    setsockopt(stalled.fd(), SOL_SOCKET, SO_RCVBUF, &small, sizeof small);
    Client garbage = Client::connect_unix(sock);
    Client oversize = Client::connect_unix(sock);
    expect_greeting(good);
    watch(good);  // starts the replay
    ASSERT_TRUE(stalled.send("?WATCH={\"enable\":true};"));  // ... and never reads
    ASSERT_TRUE(garbage.send("hello\n?FOO;\n\x01\x02\xff;\n?WATCH={\"enable\":1};\n"));
    ASSERT_TRUE(oversize.send(std::string(9000, 'A')));

    const StreamCheck s = read_tpvs_to_eof(good, rec, 10s);
    EXPECT_EQ(s.tpv, epochs) << d.log();
    EXPECT_EQ(d.wait(20s), 0) << d.log();

    const std::string g = garbage.read_all(2s);
    EXPECT_NE(g.find("\"class\":\"ERROR\""), std::string::npos) << g;
    EXPECT_TRUE(garbage.eof());
    const std::string o = oversize.read_all(2s);
    EXPECT_NE(o.find("longer than 8192"), std::string::npos) << o;
    EXPECT_TRUE(oversize.eof());
    // The stalled client was cut off: it got only a part of the stream, then EOF/reset.
    const std::string st = stalled.read_all(2s);
    std::size_t tpvs = 0;
    for (std::size_t p = 0; (p = st.find("\"class\":\"TPV\"", p)) != std::string::npos; ++p) ++tpvs;
    EXPECT_LT(tpvs, epochs);
    EXPECT_TRUE(stalled.eof());
    const std::string log = d.log();
    EXPECT_NE(log.find("dropped_stalled 1"), std::string::npos) << log;
    EXPECT_NE(log.find("dropped_garbage 2"), std::string::npos) << log;
}

TEST(Seamposd, AnswersRequestsRefusesASecondDaemonAndCleansUpOnSigterm) {
    TempDir tmp;
    const auto sock = tmp.path / "run" / "s.sock";  // parent folder does not exist yet
    DaemonProcess d({"--socket", sock.string(), "--log-level", "debug"}, tmp.path / "log");
    Client c = Client::connect_unix(sock);
    ASSERT_GE(c.fd(), 0) << d.log();
    expect_greeting(c);
    EXPECT_EQ(std::filesystem::status(sock).permissions() & std::filesystem::perms::all,
              std::filesystem::perms::owner_read | std::filesystem::perms::owner_write |
                  std::filesystem::perms::group_read | std::filesystem::perms::group_write);
    ASSERT_TRUE(c.send("?DEVICES;?POLL;\n?VERSION;?STATUS;?BOGUS;"));
    const auto devices = c.read_json(5s);
    ASSERT_TRUE(devices);
    EXPECT_EQ((*devices)["class"], "DEVICES");
    EXPECT_TRUE((*devices)["devices"].empty());
    const auto poll = c.read_json(5s);
    ASSERT_TRUE(poll);
    EXPECT_EQ((*poll)["class"], "POLL");
    EXPECT_TRUE((*poll)["tpv"].empty());
    EXPECT_EQ((*c.read_json(5s))["class"], "VERSION");
    const auto status = c.read_json(5s);
    ASSERT_TRUE(status);
    EXPECT_EQ((*status)["clients"]["connected"], 1);
    // Every module's counters, listed by the module: the peer link's and FTM's too.
    EXPECT_TRUE((*status)["engine"].contains("peer_received")) << status->dump();
    EXPECT_TRUE((*status)["ftm"].contains("ranges_used")) << status->dump();
    const auto error = c.read_json(5s);
    ASSERT_TRUE(error);
    EXPECT_EQ((*error)["class"], "ERROR");

    DaemonProcess second({"--socket", sock.string()}, tmp.path / "log2");
    EXPECT_EQ(second.wait(10s), 1);
    EXPECT_NE(second.log().find("already listening"), std::string::npos) << second.log();
    EXPECT_TRUE(std::filesystem::exists(sock));

    d.signal(SIGTERM);
    EXPECT_EQ(d.wait(10s), 0) << d.log();
    EXPECT_FALSE(std::filesystem::exists(sock));
}

TEST(Seamposd, ReplacesAStaleSocketFile) {
    TempDir tmp;
    const auto sock = tmp.path / "s.sock";
    {
        // A socket file nobody listens on, as a killed daemon leaves behind.
        const int fd = ::socket(AF_UNIX, SOCK_STREAM, 0);
        sockaddr_un addr{};
        addr.sun_family = AF_UNIX;
        std::strncpy(addr.sun_path, sock.c_str(), sizeof addr.sun_path - 1);
        ASSERT_EQ(::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr), 0);
        ::close(fd);
    }
    ASSERT_TRUE(std::filesystem::is_socket(sock));
    DaemonProcess d({"--socket", sock.string()}, tmp.path / "log");
    Client c = Client::connect_unix(sock);
    ASSERT_GE(c.fd(), 0) << d.log();
    expect_greeting(c);
    d.signal(SIGINT);
    EXPECT_EQ(d.wait(10s), 0) << d.log();
}

TEST(Seamposd, SighupReloadsLogLevelAndErrorModel) {
    TempDir tmp;
    const auto rec = make_recording(tmp.path / "rec", 5, 0.5, 1);
    const auto cfg = tmp.path / "seampos.toml";
    std::ofstream(cfg) << "[daemon]\nlog_level = \"info\"\n";
    const auto sock = tmp.path / "s.sock";
    DaemonProcess d({"--config", cfg.string(), "--socket", sock.string()}, tmp.path / "log");
    Client c = Client::connect_unix(sock);
    ASSERT_GE(c.fd(), 0) << d.log();
    // The log level alone: the engine (and what it learnt) stays.
    std::ofstream(cfg) << "[daemon]\nlog_level = \"debug\"\n";
    d.signal(SIGHUP);
    EXPECT_TRUE(d.wait_for_log("configuration reloaded (log level debug)", 5s)) << d.log();
    EXPECT_EQ(d.log().find("engine rebuilt"), std::string::npos) << d.log();
    std::ofstream(cfg) << "[daemon]\nlog_level = \"info\"\n[engine.gnss]\nuere_m = 2.5\n";
    d.signal(SIGHUP);
    EXPECT_TRUE(d.wait_for_log("configuration reloaded (log level info)", 5s)) << d.log();
    EXPECT_TRUE(d.wait_for_log("engine rebuilt (uere_m 2.5)", 5s)) << d.log();
    // Any engine key rebuilds it; the hand-written comparison before missed these.
    // `ftm = false` is the previous release's key: read, and logged with its new name.
    std::ofstream(cfg) << "[daemon]\nlog_level = \"trace\"\n[engine.gnss]\nuere_m = 2.5\n"
                          "[engine.wifi]\nmax_located_sigma_m = 8.0\nftm = false\n";
    d.signal(SIGHUP);
    EXPECT_TRUE(d.wait_for_log("configuration reloaded (log level trace)", 5s)) << d.log();
    EXPECT_NE(d.log().find("key 'engine.wifi.ftm': renamed: write 'engine.wifi.ftm.enabled'"), std::string::npos)
        << d.log();
    const std::string log = d.log();
    const auto second = log.find("configuration reloaded (log level info)");
    ASSERT_NE(second, std::string::npos) << log;
    EXPECT_NE(log.find("engine rebuilt", second), std::string::npos) << log;
    // A broken file is refused and the daemon keeps running on the old settings.
    std::ofstream(cfg) << "[daemon]\nlog_level = \"shouty\"\n";
    d.signal(SIGHUP);
    EXPECT_TRUE(d.wait_for_log("config not reloaded", 5s)) << d.log();
    EXPECT_NE(d.log().find("seampos.toml:2"), std::string::npos) << d.log();
    d.signal(SIGTERM);
    EXPECT_EQ(d.wait(10s), 0) << d.log();
}

TEST(Seamposd, ConfigErrorIsReportedWithFileAndLine) {
    TempDir tmp;
    const auto cfg = tmp.path / "bad.toml";
    std::ofstream(cfg) << "[daemon]\n\nsokcet = \"/x\"\n";
    DaemonProcess d({"--config", cfg.string()}, tmp.path / "log");
    EXPECT_EQ(d.wait(10s), 1);
    EXPECT_NE(d.log().find("bad.toml:3: key 'daemon.sokcet': unknown key"), std::string::npos) << d.log();
}

TEST(Seamposd, LiveNmeaTtyOnARealPtyIsPublishedAndRecorded) {
    TempDir tmp;
    const int master = ::posix_openpt(O_RDWR | O_NOCTTY);
    ASSERT_GE(master, 0);
    ASSERT_EQ(::grantpt(master), 0);
    ASSERT_EQ(::unlockpt(master), 0);
    const std::string slave = ::ptsname(master);
    const auto sock = tmp.path / "s.sock";
    const auto rec_dir = tmp.path / "recorded";
    DaemonProcess d({"--socket", sock.string(), "--nmea-tty", slave + ":9600", "--record",
                     rec_dir.string()},
                    tmp.path / "log");
    Client c = Client::connect_unix(sock);
    ASSERT_GE(c.fd(), 0) << d.log();
    expect_greeting(c);
    ASSERT_TRUE(c.send("?WATCH={\"enable\":true,\"json\":true};"));
    // The receiver: feed the synthetic recording's sentences through the pty, paced.
    const auto rec = make_recording(tmp.path / "src", 6, 0.5, 2);
    std::ifstream in(rec.dir / "dev0" / "gnss.nmea");
    for (std::string line; std::getline(in, line);) {
        const std::string sentence = line.substr(line.find(' ') + 1) + "\r\n";
        ASSERT_EQ(::write(master, sentence.data(), sentence.size()), static_cast<ssize_t>(sentence.size()));
        std::this_thread::sleep_for(20ms);
    }
    std::size_t tpv = 0;
    while (auto j = c.read_json(3s)) {
        if (j->value("class", "") != "TPV") continue;
        ++tpv;
        EXPECT_EQ((*j)["device"], "gnss0");
        EXPECT_NEAR((*j)["lat"].get<double>(), rec.lat0_deg, 0.01);
        if (tpv >= 5) break;  // the last epoch may wait for the silence timeout
    }
    EXPECT_GE(tpv, 5u) << d.log();
    d.signal(SIGTERM);
    EXPECT_EQ(d.wait(10s), 0) << d.log();
    ::close(master);
    // The recorder flushed at exit: every sentence is in the recording, with its receive time.
    std::ifstream recorded(rec_dir / "gnss0" / "gnss.nmea");
    std::size_t lines = 0;
    for (std::string line; std::getline(recorded, line);) {
        ++lines;
        EXPECT_NE(line.find(" $GP"), std::string::npos) << line;
    }
    EXPECT_EQ(lines, 12u);
    EXPECT_TRUE(std::filesystem::exists(rec_dir / "recording.json"));
}
