#include <gtest/gtest.h>

#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cstdio>
#include <thread>

#include "tests/drivers/replay/support.hpp"
#include "tools/client.hpp"

namespace seampos {
namespace {

using nlohmann::json;

const json kTpv = json::parse(R"({"class":"TPV","device":"dev0","mode":3,"time":"2024-03-15T10:00:05.000Z",
  "lat":51.99901234,"lon":-0.98704567,"alt":100.25,"eph":3.14,"speed":1.4,"source":"gnss"})");

TEST(ClientFormat, TpvLineHasEveryField) {
    const std::string line = tools::format_tpv(kTpv);
    for (const char* want : {"2024-03-15T10:00:05.000Z", "gnss", "3D", "lat 51.9990123", "lon -0.9870457",
                             "alt 100.2 m", "eph 3.1 m", "speed 1.40 m/s"}) {
        EXPECT_NE(line.find(want), std::string::npos) << want << " in " << line;
    }
    const std::string bare = tools::format_tpv(json::parse(R"({"class":"TPV","mode":1})"));
    EXPECT_NE(bare.find("nofix"), std::string::npos);
    EXPECT_NE(bare.find("lat - lon - alt - eph - speed -"), std::string::npos) << bare;
}

TEST(ClientFormat, StatusListsDevicesSourcesAndCounters) {
    const json devices = json::parse(
        R"({"class":"DEVICES","devices":[{"class":"DEVICE","path":"/dev/ttyACM0","driver":"nmea-tty"}]})");
    const json status = json::parse(R"({"class":"STATUS","release":"0.1.0","uptime_s":12.5,
      "sources":[{"name":"nmea-tty:gnss0","fd_open":true,"finished":false,"counters":{"lines":42,"fixes":7}}],
      "engine":{"fixes_out":7},"clients":{"connected":1}})");
    const std::string text = tools::format_status(devices, status);
    for (const char* want : {"/dev/ttyACM0  driver nmea-tty", "nmea-tty:gnss0  open", "lines 42", "fixes 7",
                             "engine: fixes_out 7", "clients: connected 1", "uptime 12.5 s", "release 0.1.0"}) {
        EXPECT_NE(text.find(want), std::string::npos) << want << " in\n" << text;
    }
    EXPECT_NE(tools::format_status(devices, json()).find("not available"), std::string::npos);
}

TEST(ClientParse, LinesAndEndpoints) {
    tools::LineSplitter s;
    s.append("{\"a\":1}\r\n{\"b\"");
    EXPECT_EQ(s.next_line().value_or("?"), "{\"a\":1}");
    EXPECT_FALSE(s.next_line().has_value());
    s.append(":2}\n");
    EXPECT_EQ(s.next_line().value_or("?"), "{\"b\":2}");
    const auto e = tools::parse_tcp_endpoint("127.0.0.1:2947");
    EXPECT_EQ(e.tcp_host, "127.0.0.1");
    EXPECT_EQ(e.tcp_port, 2947);
    EXPECT_EQ(tools::parse_tcp_endpoint("[::1]:5").tcp_host, "::1");
    EXPECT_THROW(tools::parse_tcp_endpoint("localhost"), tools::ClientError);
    EXPECT_THROW(tools::parse_tcp_endpoint("localhost:0"), tools::ClientError);
    EXPECT_THROW(tools::parse_tcp_endpoint("localhost:99999"), tools::ClientError);
}

// A one-connection server on a real Unix socket that answers commands like seamposd.
class FakeDaemon {
public:
    explicit FakeDaemon(std::filesystem::path path) : path_(std::move(path)) {
        listen_fd_ = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
        sockaddr_un addr{};
        addr.sun_family = AF_UNIX;
        std::snprintf(addr.sun_path, sizeof addr.sun_path, "%s", path_.c_str());
        EXPECT_EQ(::bind(listen_fd_, reinterpret_cast<sockaddr*>(&addr), sizeof addr), 0);
        EXPECT_EQ(::listen(listen_fd_, 4), 0);
        thread_ = std::thread([this] { serve(); });
    }
    ~FakeDaemon() {
        thread_.join();
        ::close(listen_fd_);
    }
    std::string received;

private:
    // MSG_NOSIGNAL: the client may have hung up already (watch --count).
    void reply(int fd, const std::string& text) { (void)!::send(fd, text.data(), text.size(), MSG_NOSIGNAL); }
    void serve() {
        pollfd p{listen_fd_, POLLIN, 0};
        if (::poll(&p, 1, 5000) <= 0) return;
        const int fd = ::accept(listen_fd_, nullptr, nullptr);
        char buf[1024];
        std::string pending;
        for (int rounds = 0; rounds < 2; ++rounds) {
            pollfd c{fd, POLLIN, 0};
            if (::poll(&c, 1, 3000) <= 0) break;
            const ssize_t n = ::read(fd, buf, sizeof buf);
            if (n <= 0) break;
            pending.append(buf, static_cast<std::size_t>(n));
            received += std::string(buf, static_cast<std::size_t>(n));
            for (auto semi = pending.find(';'); semi != std::string::npos; semi = pending.find(';')) {
                answer(fd, pending.substr(0, semi));
                pending.erase(0, semi + 1);
            }
        }
        ::close(fd);
    }
    void answer(int fd, const std::string& cmd) {
        if (cmd.rfind("?WATCH", 0) == 0) {
            reply(fd, "{\"class\":\"VERSION\",\"release\":\"0.1.0\",\"proto_major\":3,\"proto_minor\":14}\r\n"
                      "{\"class\":\"DEVICES\",\"devices\":[]}\r\n{\"class\":\"WATCH\",\"enable\":true}\r\n");
            for (int i = 0; i < 3; ++i) {
                json t = kTpv;
                t["time"] = "2024-03-15T10:00:0" + std::to_string(i) + ".000Z";
                reply(fd, t.dump() + "\r\n" + (i == 0 ? "not json at all\r\n" : ""));
            }
        } else if (cmd == "?DEVICES") {
            reply(fd, R"({"class":"DEVICES","devices":[{"class":"DEVICE","path":"demo","driver":"replay"}]})"
                      "\r\n");
        } else if (cmd == "?STATUS") {
            reply(fd, R"({"class":"STATUS","release":"0.1.0","uptime_s":3.0,"sources":[],"engine":{},"clients":{}})"
                      "\r\n");
        }
    }
    std::filesystem::path path_;
    int listen_fd_ = -1;
    std::thread thread_;
};

std::pair<int, std::string> run(const std::string& args) {
    const std::string cmd = std::string(SEAMPOS_CLI_PATH) + " " + args + " 2>&1";
    FILE* p = ::popen(cmd.c_str(), "r");
    std::string out;
    char buf[512];
    while (p != nullptr && std::fgets(buf, sizeof buf, p) != nullptr) out += buf;
    const int status = p != nullptr ? ::pclose(p) : -1;
    return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
}

TEST(ClientCli, WatchPrintsCountTpvLines) {
    test::TempDir dir;
    const auto sock = dir / "s.sock";
    std::pair<int, std::string> r;
    {
        FakeDaemon d(sock);
        r = run("watch --socket " + sock.string() + " --count 2");
        EXPECT_EQ(d.received, R"(?WATCH={"enable":true,"json":true};)");
    }
    EXPECT_EQ(r.first, 0) << r.second;
    json t0 = kTpv, t1 = kTpv;
    t0["time"] = "2024-03-15T10:00:00.000Z";
    t1["time"] = "2024-03-15T10:00:01.000Z";
    EXPECT_EQ(r.second, tools::format_tpv(t0) + "\n" + tools::format_tpv(t1) + "\n");
}

TEST(ClientCli, GetJsonPrintsTheFirstTpv) {
    test::TempDir dir;
    const auto sock = dir / "s.sock";
    FakeDaemon d(sock);
    const auto r = run("get --json --socket " + sock.string());
    ASSERT_EQ(r.first, 0) << r.second;
    const json j = json::parse(r.second);
    EXPECT_EQ(j["time"], "2024-03-15T10:00:00.000Z");
    EXPECT_EQ(j["lat"], kTpv["lat"]);
}

TEST(ClientCli, StatusAsksDevicesThenStatus) {
    test::TempDir dir;
    const auto sock = dir / "s.sock";
    std::pair<int, std::string> r;
    {
        FakeDaemon d(sock);
        r = run("status --socket " + sock.string());
        EXPECT_EQ(d.received, "?DEVICES;?STATUS;");
    }
    ASSERT_EQ(r.first, 0) << r.second;
    EXPECT_NE(r.second.find("demo  driver replay"), std::string::npos) << r.second;
    EXPECT_NE(r.second.find("uptime 3.0 s"), std::string::npos) << r.second;
}

TEST(ClientCli, ClearErrorWhenTheDaemonIsNotRunning) {
    test::TempDir dir;
    const auto r = run("get --socket " + (dir / "none.sock").string());
    EXPECT_EQ(r.first, 1);
    EXPECT_NE(r.second.find("cannot connect to seamposd at"), std::string::npos) << r.second;
    EXPECT_NE(r.second.find("is seamposd running?"), std::string::npos) << r.second;
}

}  // namespace
}  // namespace seampos
