// seamposd's clock mapping end to end: the demo recording (PPS edges from a
// device clock with an offset and a 20 ppm drift) replayed through the real
// binary, read by a client that asked for PPS. The expected mapping comes from
// the recording's own files: pps.csv (edge times in the device clock) paired
// with truth.csv (the UTC second each edge marks).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "harness.hpp"

using namespace seampos::test;
using namespace std::chrono_literals;
using nlohmann::json;

namespace {

// utc − utc0 = b·(mono − mono0) + c, fitted over every edge (relative values keep doubles exact).
struct LinearClock {
    std::int64_t mono0 = 0, utc0 = 0;
    double b = 1.0, c = 0.0;
    double max_residual_ns = 0.0;
    double utc_minus_mono(std::int64_t mono) const {
        const double dm = static_cast<double>(mono - mono0);
        return static_cast<double>(utc0 - mono0) + b * dm + c - dm;
    }
    double rate_ppb() const { return (b - 1.0) * 1e9; }
};

std::vector<std::int64_t> first_column(const std::filesystem::path& csv) {
    std::vector<std::int64_t> out;
    std::ifstream in(csv);
    std::string line;
    std::getline(in, line);  // header
    while (std::getline(in, line)) {
        if (!line.empty()) out.push_back(std::stoll(line.substr(0, line.find(','))));
    }
    return out;
}

LinearClock fit_recording_clock(const std::filesystem::path& rec) {
    const auto edges = first_column(rec / "dev0" / "pps.csv");
    const auto truth = first_column(rec / "truth.csv");
    LinearClock f;
    const std::size_t n = std::min(edges.size(), truth.size());
    if (n < 10) return f;
    f.mono0 = edges[0];
    f.utc0 = truth[0];
    double sx = 0, sy = 0, sxx = 0, sxy = 0;
    for (std::size_t i = 0; i < n; ++i) {
        const double x = static_cast<double>(edges[i] - f.mono0);
        const double y = static_cast<double>(truth[i] - f.utc0);
        sx += x; sy += y; sxx += x * x; sxy += x * y;
    }
    const double nn = static_cast<double>(n);
    f.b = (nn * sxy - sx * sy) / (nn * sxx - sx * sx);
    f.c = (sy - f.b * sx) / nn;
    for (std::size_t i = 0; i < n; ++i) {
        const double x = static_cast<double>(edges[i] - f.mono0);
        const double y = static_cast<double>(truth[i] - f.utc0);
        f.max_residual_ns = std::max(f.max_residual_ns, std::fabs(y - (f.b * x + f.c)));
    }
    return f;
}

std::int64_t sec_nsec(const json& j, const char* sec, const char* nsec) {
    return j[sec].get<std::int64_t>() * 1'000'000'000LL + j[nsec].get<std::int64_t>();
}

}  // namespace

TEST(SeamposdClock, DemoReplayPublishesPpsQualityClockMatchingTheRecording) {
    const std::filesystem::path rec = DEMO_RECORDING_DIR;
    ASSERT_TRUE(std::filesystem::exists(rec / "dev0" / "pps.csv")) << rec;
    const LinearClock expected = fit_recording_clock(rec);
    // Each edge must be one second of truth: otherwise the pairing above is wrong.
    ASSERT_LT(expected.max_residual_ns, 2.0);
    const auto edges = first_column(rec / "dev0" / "pps.csv");
    const std::set<std::int64_t> edge_set(edges.begin(), edges.end());

    TempDir tmp;
    const auto sock = tmp.path / "s.sock";
    DaemonProcess d({"--socket", sock.string(), "--replay", rec.string(), "--fast", "--wait-client"},
                    tmp.path / "log");
    Client c = Client::connect_unix(sock);
    ASSERT_TRUE(c.send("?WATCH={\"enable\":true,\"json\":true,\"pps\":true};\n"));

    std::size_t clocks = 0, pps_clocks = 0, pps = 0, toff = 0, tpv_with_ept = 0;
    double worst_err_over_sigma = 0.0, sum_sq_err = 0.0, sum_sigma = 0.0;
    double steady_sq_err = 0.0, steady_sigma = 0.0;  // from the 30th PPS-quality epoch on
    std::size_t steady = 0;
    json last_clock;
    while (auto j = c.read_json(5s)) {
        const std::string cls = j->value("class", "");
        if (cls == "CLOCK") {
            ++clocks;
            EXPECT_EQ((*j)["device"], "dev0");
            if ((*j)["quality"] != "pps") continue;
            ++pps_clocks;
            const double offset = (*j)["offset_ns"].get<double>() + (*j)["frac_ns"].get<double>();
            const double sigma = (*j)["sigma_ns"].get<double>();
            const double err = offset - expected.utc_minus_mono((*j)["t_ref_mono_ns"].get<std::int64_t>());
            EXPECT_LE(std::fabs(err), 3.0 * sigma + 1.0) << j->dump();
            worst_err_over_sigma = std::max(worst_err_over_sigma, std::fabs(err) / sigma);
            sum_sq_err += err * err;
            sum_sigma += sigma;
            if (pps_clocks >= 30) {
                ++steady;
                steady_sq_err += err * err;
                steady_sigma += sigma;
            }
            last_clock = *j;
        } else if (cls == "PPS") {
            ++pps;
            // The edge's own device time, labelled with the UTC second it marks.
            const std::int64_t clock_ns = sec_nsec(*j, "clock_sec", "clock_nsec");
            EXPECT_TRUE(edge_set.count(clock_ns)) << j->dump();
            EXPECT_EQ((*j)["real_nsec"], 0);
            const double utc = static_cast<double>(clock_ns) + expected.utc_minus_mono(clock_ns);
            EXPECT_NEAR(static_cast<double>(sec_nsec(*j, "real_sec", "real_nsec")), utc, 1e3) << j->dump();
            EXPECT_LT((*j)["precision"].get<int>(), -10);
        } else if (cls == "TOFF") {
            ++toff;
            // NMEA time of the epoch versus when its last sentence arrived: the
            // arrival is later than the named second by the receiver's latency.
            const std::int64_t clock_ns = sec_nsec(*j, "clock_sec", "clock_nsec");
            const double utc_rx = static_cast<double>(clock_ns) + expected.utc_minus_mono(clock_ns);
            const double latency_s = (utc_rx - static_cast<double>(sec_nsec(*j, "real_sec", "real_nsec"))) * 1e-9;
            EXPECT_GT(latency_s, 0.0) << j->dump();
            EXPECT_LT(latency_s, 1.0) << j->dump();
        } else if (cls == "TPV" && j->contains("ept")) {
            ++tpv_with_ept;
            EXPECT_GT((*j)["ept"].get<double>(), 0.0);
        }
    }
    EXPECT_EQ(d.wait(5s), 0) << d.log();
    EXPECT_GE(clocks, edges.size() - 2);
    EXPECT_GE(pps_clocks, edges.size() - 3);
    EXPECT_GE(pps, edges.size() - 3);
    EXPECT_GE(toff, edges.size() - 1);
    EXPECT_GE(tpv_with_ept, edges.size() - 1);
    ASSERT_FALSE(last_clock.is_null());
    // 20 ppm fast device clock: UTC gains 1/(1 + 20e-6) − 1 ≈ −19999.6 ppb on it.
    EXPECT_NEAR(last_clock["rate_ppb"].get<double>(), expected.rate_ppb(), 5.0) << last_clock.dump();
    EXPECT_NEAR(expected.rate_ppb(), -20000.0, 1.0);
    EXPECT_LT(last_clock["sigma_ns"].get<double>(), 1000.0);
    ASSERT_GT(steady, 0u);
    std::printf("[time-figures] demo: %zu pps CLOCKs, rms offset error %.1f ns, mean sigma %.1f ns, "
                "worst |err|/sigma %.2f; from the 30th on: rms %.1f ns, mean sigma %.1f ns; "
                "final rate %.3f ppb (recording %.3f), sigma %.1f ns\n",
                pps_clocks, std::sqrt(sum_sq_err / static_cast<double>(pps_clocks)),
                sum_sigma / static_cast<double>(pps_clocks), worst_err_over_sigma,
                std::sqrt(steady_sq_err / static_cast<double>(steady)),
                steady_sigma / static_cast<double>(steady),
                last_clock["rate_ppb"].get<double>(), expected.rate_ppb(), last_clock["sigma_ns"].get<double>());
}

TEST(SeamposdClock, PollAndStatusCarryTheClockAndNonPpsWatchersGetNoTimeObjects) {
    const std::filesystem::path rec = DEMO_RECORDING_DIR;
    TempDir tmp;
    const auto sock = tmp.path / "s.sock";
    DaemonProcess d({"--socket", sock.string(), "--replay", rec.string(), "--fast", "--wait-client"},
                    tmp.path / "log");
    Client c = Client::connect_unix(sock);
    ASSERT_TRUE(c.send("?WATCH={\"enable\":true,\"json\":true};\n"));
    std::size_t tpv = 0, clocks = 0;
    while (auto j = c.read_json(5s)) {
        const std::string cls = j->value("class", "");
        EXPECT_NE(cls, "PPS");
        EXPECT_NE(cls, "TOFF");
        if (cls == "TPV") ++tpv;
        if (cls == "CLOCK") ++clocks;
        if (tpv == 20 && cls == "TPV") {
            ASSERT_TRUE(c.send("?POLL;?STATUS;\n"));
        }
        if (cls == "POLL") {
            ASSERT_EQ((*j)["clock"].size(), 1u) << j->dump();
            EXPECT_EQ((*j)["clock"][0]["class"], "CLOCK");
            EXPECT_EQ((*j)["clock"][0]["quality"], "pps");
            ASSERT_EQ((*j)["tpv"].size(), 1u);
            EXPECT_TRUE((*j)["tpv"][0].contains("ept"));
        }
        if (cls == "STATUS") {
            ASSERT_EQ((*j)["clocks"].size(), 1u) << j->dump();
            const json& k = (*j)["clocks"][0];
            EXPECT_EQ(k["device"], "dev0");
            EXPECT_EQ(k["quality"], "pps");
            EXPECT_GE(k["counters"]["edges"].get<int>(), 19);
            EXPECT_EQ(k["counters"]["gated"], 0);
        }
    }
    EXPECT_EQ(d.wait(5s), 0) << d.log();
    EXPECT_GT(tpv, 100u);
    EXPECT_EQ(clocks, tpv);
}
