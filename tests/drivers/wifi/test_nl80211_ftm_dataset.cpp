// The real FTM dataset (../shared/data/captures/ftm-dataset, matey97/evaluation-
// wifi-rtt, ODC-By) through the whole nl80211 range path: each measurement is
// built as the kernel's PEER_MEASUREMENT_RESULT, parsed back, turned into a
// WifiRange, recorded into ftm.pcap and read back. Distances and their std must
// survive exactly; the dataset's own bias/spread against ground truth is printed.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "drivers/wifi/nl80211_msg.hpp"
#include "drivers/wifi/nl80211_pcap.hpp"
#include "support/shared_data.hpp"

namespace nl = seampos::drivers::wifi::nl80211;
namespace fs = std::filesystem;

namespace {

constexpr int kFamily = 0x1c;

struct Row {
    seampos::hal::MacAddress ap{};
    std::int64_t distance_mm = 0;
    std::uint64_t std_mm = 0;
    std::uint32_t attempted = 0;
    std::uint32_t successful = 0;
    std::optional<std::int64_t> real_mm;
};

std::vector<std::string> split(const std::string& line) {
    std::vector<std::string> out;
    std::stringstream ss(line);
    std::string f;
    while (std::getline(ss, f, ',')) out.push_back(f);
    return out;
}

seampos::hal::MacAddress parse_mac(const std::string& s) {
    const auto m = seampos::hal::MacAddress::parse(s);
    EXPECT_TRUE(m) << s;
    return m.value_or(seampos::hal::MacAddress{});
}

// Rows with Status 0 (success) of one of the per-measurement CSVs.
std::vector<Row> read_rows(const fs::path& file) {
    std::ifstream in(file);
    std::string line;
    std::getline(in, line);
    const auto head = split(line);
    std::map<std::string, std::size_t> col;
    for (std::size_t i = 0; i < head.size(); ++i) col[head[i]] = i;
    std::vector<Row> rows;
    while (std::getline(in, line)) {
        if (!line.empty() && line.back() == '\r') line.pop_back();
        const auto f = split(line);
        if (f.size() <= col.at("Successful Measurements") || f[col.at("Status")] != "0") continue;
        Row r;
        r.ap = parse_mac(f[col.at("AP MAC Address")]);
        r.distance_mm = std::stoll(f[col.at("Distance (mm)")]);
        r.std_mm = std::stoull(f[col.at("Std Dev (mm)")]);
        r.attempted = static_cast<std::uint32_t>(std::stoul(f[col.at("Attempted Measurements")]));
        r.successful = static_cast<std::uint32_t>(std::stoul(f[col.at("Successful Measurements")]));
        if (auto it = col.find("Real Distance (mm)"); it != col.end() && f.size() > it->second) {
            r.real_mm = std::stoll(f[it->second]);
        }
        rows.push_back(r);
    }
    return rows;
}

nl::PmsrResult result_for(const Row& r, bool rtt_only) {
    nl::PmsrPeerResult peer;
    peer.addr = r.ap;
    nl::FtmResult f;
    f.num_ftmr_attempts = r.attempted;
    f.num_ftmr_successes = r.successful;
    if (rtt_only) {
        // iwlwifi style: RTT in ps only, rounded to the ps as a driver would.
        const double one_way_ps_per_mm = 1e-3 / nl::kSpeedOfLightMps * 1e12;
        f.rtt_avg_ps = std::llround(2.0 * static_cast<double>(r.distance_mm) * one_way_ps_per_mm);
    } else {
        f.dist_avg_mm = r.distance_mm;
        f.dist_variance_mm2 = r.std_mm * r.std_mm;
    }
    peer.ftm = f;
    return {0, 1, 42, {peer}};
}

}  // namespace

TEST(Nl80211FtmDataset, DistancesAndStdSurviveTheResultPath) {
    SEAMPOS_REQUIRE_SHARED(dir, "data/captures/ftm-dataset");
    const fs::path pcap = fs::path(testing::TempDir()) / "ftm-dataset.pcap";
    std::vector<Row> all;
    {
        nl::FtmPcapWriter w(pcap);
        auto announce = nl::build_family_announcement(kFamily);
        w.write(1, nl::message_bytes(announce.get()));
        std::int64_t t = 1'000'000;
        for (const char* name : {"01_rtt-poco.csv", "01_rtt-xiaomi-m2007.csv", "04_P1-rtt.csv", "04_P2-rtt.csv",
                                 "04_P3-rtt.csv"}) {
            const auto rows = read_rows(dir / name);
            EXPECT_GT(rows.size(), 500u) << name;
            for (const Row& r : rows) {
                auto msg = nl::build_pmsr_result(kFamily, result_for(r, false));
                const auto parsed = nl::parse_pmsr_result(nl::message_bytes(msg.get()), kFamily);
                ASSERT_TRUE(parsed);
                const auto& peer = parsed->peers.at(0);
                EXPECT_EQ(peer.ftm->dist_avg_mm, r.distance_mm);
                EXPECT_EQ(peer.ftm->dist_variance_mm2, r.std_mm * r.std_mm);
                const auto range = nl::to_wifi_range(peer, "phone", seampos::hal::mono_from_ns(t));
                ASSERT_TRUE(range);
                EXPECT_EQ(range->bssid, r.ap);
                EXPECT_EQ(range->range_m, static_cast<double>(r.distance_mm) / 1000.0);
                EXPECT_EQ(std::llround(std::sqrt(range->range_var_m2) * 1000.0), static_cast<long long>(r.std_mm));
                EXPECT_EQ(range->bursts_attempted, static_cast<int>(r.attempted));
                EXPECT_EQ(range->bursts_successful, static_cast<int>(r.successful));
                // The iwlwifi (RTT-only) path: within half a picosecond of light travel.
                auto rtt = nl::build_pmsr_result(kFamily, result_for(r, true));
                const auto via_rtt = nl::to_wifi_range(nl::parse_pmsr_result(rtt.get(), kFamily)->peers.at(0), "phone", {});
                ASSERT_TRUE(via_rtt);
                EXPECT_NEAR(via_rtt->range_m, range->range_m, 0.5e-12 * nl::kSpeedOfLightMps / 2 + 1e-12);
                w.write(t, nl::message_bytes(msg.get()));
                t += 100'000'000;
                all.push_back(r);
            }
        }
    }
    nl::FtmPcapCounters c;
    const auto back = nl::read_ftm_pcap(pcap, "phone", c);
    ASSERT_EQ(back.size(), all.size());
    EXPECT_EQ(c.bad_records, 0u);
    EXPECT_EQ(c.records, all.size() + 1);
    for (std::size_t i = 0; i < all.size(); ++i) {
        EXPECT_EQ(back[i].range_m, static_cast<double>(all[i].distance_mm) / 1000.0);
        EXPECT_EQ(seampos::hal::to_ns(back[i].t), 1'000'000 + static_cast<std::int64_t>(i) * 100'000'000);
    }
    // The dataset's own error against ground truth (files 01_: one AP at known distances).
    std::map<std::int64_t, std::vector<double>> err_by_real;
    double sum = 0, sum2 = 0;
    std::size_t n = 0;
    for (const Row& r : all) {
        if (!r.real_mm) continue;
        const double e = static_cast<double>(r.distance_mm - *r.real_mm) / 1000.0;
        err_by_real[*r.real_mm].push_back(e);
        sum += e;
        sum2 += e * e;
        ++n;
    }
    ASSERT_GT(n, 0u);
    const double mean = sum / static_cast<double>(n);
    const double sd = std::sqrt(sum2 / static_cast<double>(n) - mean * mean);
    std::printf("[ftm-dataset] %zu ranges through build/parse/ftm.pcap; 01_ files vs truth: n=%zu bias %+.3f m, std %.3f m\n",
                all.size(), n, mean, sd);
    for (const auto& [real, es] : err_by_real) {
        double s = 0, s2 = 0;
        for (double e : es) { s += e; s2 += e * e; }
        const double m = s / static_cast<double>(es.size());
        std::printf("[ftm-dataset]   real %.1f m: n=%zu bias %+.3f m std %.3f m\n", static_cast<double>(real) / 1000.0,
                    es.size(), m, std::sqrt(std::max(0.0, s2 / static_cast<double>(es.size()) - m * m)));
    }
    // The README's description of the data: a positive offset of about 2 m.
    EXPECT_GT(mean, 1.0);
    EXPECT_LT(mean, 3.0);
}
