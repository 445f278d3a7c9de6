// seamposd fed by a real gpsd: `seamposd --gpsd 127.0.0.1:PORT` with Debian's
// gpsd reading a real pty that carries a receiver log from gpsd's regression
// suite. gpsd is killed mid-run and restarted; the client of seamposd stays
// connected, STATUS shows the source lost and recovered, and TPVs resume.
#include <gtest/gtest.h>

#include <atomic>
#include <csignal>
#include <functional>
#include <thread>

#include "harness.hpp"
#include "support/gpsd_pty.hpp"
#include "support/shared_data.hpp"

using namespace seampos::test;
using namespace std::chrono_literals;
using nlohmann::json;

namespace {

// Writes the log's lines to the pty master, one every 25 ms, from a thread;
// paused while gpsd is down, rewound to replay the log again.
class PtyFeeder {
public:
    PtyFeeder(int master, std::vector<std::string> lines) : master_(master), lines_(std::move(lines)) {
        thread_ = std::thread([this] { loop(); });
    }
    ~PtyFeeder() {
        stop_ = true;
        thread_.join();
    }
    void pause(bool p) { paused_ = p; }
    void rewind() { rewind_ = true; }

private:
    void loop() {
        std::size_t next = 0;
        while (!stop_) {
            std::this_thread::sleep_for(25ms);
            if (rewind_.exchange(false)) next = 0;
            if (paused_ || next >= lines_.size()) continue;
            const std::string& l = lines_[next++];
            // A short write only loses part of one sentence, which gpsd drops by checksum.
            (void)!::write(master_, l.data(), l.size());
        }
    }
    int master_;
    std::vector<std::string> lines_;
    std::atomic<bool> stop_{false}, paused_{false}, rewind_{false};
    std::thread thread_;
};

struct Seen {
    std::size_t tpv = 0;
    std::size_t positioned = 0;
    json status;
};

// Reads objects until pred() holds or the time is up; asks ?STATUS every 200 ms.
bool read_until(Client& c, Seen& seen, const std::function<bool()>& pred, std::chrono::milliseconds limit) {
    const auto deadline = std::chrono::steady_clock::now() + limit;
    auto next_status = std::chrono::steady_clock::now();
    while (!pred()) {
        const auto now = std::chrono::steady_clock::now();
        if (now >= deadline || c.eof()) return false;
        if (now >= next_status) {
            if (!c.send("?STATUS;\n")) return false;
            next_status = now + 200ms;
        }
        const auto j = c.read_json(100ms);
        if (!j) continue;
        const std::string cls = j->value("class", "");
        if (cls == "STATUS") seen.status = *j;
        if (cls != "TPV") continue;
        ++seen.tpv;
        EXPECT_EQ((*j)["device"], "gnss0");
        if (j->contains("lat")) {
            ++seen.positioned;
            EXPECT_NEAR((*j)["lat"].get<double>(), 44.0688, 1e-3);
            EXPECT_NEAR((*j)["lon"].get<double>(), -121.3142, 1e-3);
        }
    }
    return true;
}

std::uint64_t engine_counter(const json& status, const char* key) {
    if (!status.contains("engine") || !status["engine"].contains(key)) return 0;
    return status["engine"][key].get<std::uint64_t>();
}

}  // namespace

TEST(SeamposdGpsd, ServesThroughAGpsdRestartWithTheClientStayingConnected) {
    SEAMPOS_REQUIRE_SHARED(log, "data/gpsd-regress/mt3339.log");
    if (!std::filesystem::exists(kGpsdPath)) {
        if (running_in_ci()) FAIL() << kGpsdPath << " missing (scripts/install-deps.sh installs gpsd)";
        GTEST_SKIP() << kGpsdPath << " not installed";
    }
    GpsdOnPty gpsd;
    ASSERT_TRUE(gpsd.ready());
    ASSERT_TRUE(gpsd.start()) << "gpsd did not listen on port " << gpsd.port();
    PtyFeeder feed(gpsd.master(), receiver_lines(log));

    TempDir tmp;
    const auto sock = tmp.path / "s.sock";
    DaemonProcess d({"--socket", sock.string(), "--gpsd", "127.0.0.1:" + std::to_string(gpsd.port())},
                    tmp.path / "log");
    Client c = Client::connect_unix(sock);
    ASSERT_TRUE(c.send("?WATCH={\"enable\":true,\"json\":true};\n"));
    Seen seen;

    // 1. Fixes at the log's position, through gpsd and seamposd.
    ASSERT_TRUE(read_until(c, seen, [&] { return seen.positioned >= 5; }, 15s))
        << "TPVs " << seen.tpv << ", positioned " << seen.positioned << "\n" << d.log();

    // 2. gpsd dies: the source is lost, the client keeps its connection.
    feed.pause(true);
    gpsd.stop();
    ASSERT_TRUE(read_until(c, seen, [&] { return engine_counter(seen.status, "source_events_lost") >= 1; }, 10s))
        << seen.status.dump() << "\n" << d.log();
    EXPECT_FALSE(c.eof());
    const std::size_t before = seen.positioned;

    // 3. gpsd is back on the same pty: the source recovers and TPVs resume.
    ASSERT_TRUE(gpsd.start());
    feed.rewind();
    feed.pause(false);
    ASSERT_TRUE(read_until(c, seen, [&] { return engine_counter(seen.status, "source_events_recovered") >= 1; }, 15s))
        << seen.status.dump() << "\n" << d.log();
    ASSERT_TRUE(read_until(c, seen, [&] { return seen.positioned >= before + 5; }, 15s))
        << "TPVs after the restart: " << seen.positioned - before << "\n" << d.log();
    EXPECT_FALSE(c.eof());
    EXPECT_EQ(engine_counter(seen.status, "source_events_lost"), 1u) << seen.status.dump();
    const json& src = seen.status["sources"][0];
    EXPECT_EQ(src["name"], "gpsd:gnss0");
    EXPECT_TRUE(src["fd_open"].get<bool>());
    EXPECT_EQ(seen.status["clients"]["accepted"], 1) << "the same client throughout";
    // gpsd's TPVs carry time, so the device has an NMEA-quality clock mapping.
    ASSERT_EQ(seen.status["clocks"].size(), 1u) << seen.status.dump();
    EXPECT_EQ(seen.status["clocks"][0]["device"], "gnss0");
    d.signal(SIGTERM);
    EXPECT_EQ(d.wait(5s), 0) << d.log();
}
