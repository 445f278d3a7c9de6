// AP-location scoring (tools/eval/eval_aps): the sampling metrics on hand-made
// samples, the Table 4-1 test parsing, the WiFi fix bound against its closed
// form, and the thesis rows reading the per-test runs.
#include <gtest/gtest.h>

#include <cmath>

#include "hal/units.hpp"
#include "tools/eval/eval_aps.hpp"
#include "tools/eval/eval_thesis.hpp"
#include "tools/sim/scenario.hpp"

namespace seampos {
namespace {

using eval::ApSample;
using eval::ApTruth;
using nlohmann::json;

constexpr std::int64_t kS = 1'000'000'000;
constexpr double kC_m_per_ns = hal::kSpeedOfLightMps * 1e-9;

ApSample sample(const std::string& dev, std::int64_t t_s, const std::string& bssid, double e, double n,
                std::optional<double> bound) {
    return {dev, t_s * kS, bssid, Eigen::Vector3d(e, n, 7.0), bound};
}

TEST(EvalAps, MetricsOverDeviceApSecondSamples) {
    const std::vector<ApTruth> aps = {{"02:5E:A0:01:00:01", {10.0, 0.0, 3.0}},
                                      {"02:5e:a0:01:00:02", {0.0, 0.0, 3.0}}};
    // AP 1 (upper-case in the samples, matched case-insensitively): errors 3, 4 (dev a), 5 (dev b).
    // The height never counts (7 m against 3 m).
    const std::vector<ApSample> samples = {
        sample("a", 100, "02:5E:A0:01:00:01", 13.0, 0.0, 2.0),
        sample("a", 101, "02:5E:A0:01:00:01", 10.0, 4.0, std::nullopt),
        sample("b", 101, "02:5E:A0:01:00:01", 10.0, -5.0, 4.0),
        sample("b", 102, "AA:BB:CC:DD:EE:FF", 0.0, 0.0, 1.0),  // not in aps.csv
    };
    const auto m = eval::ap_metrics(samples, aps, 90 * kS);
    ASSERT_EQ(m.rows.size(), 2u);
    const auto& r = m.rows[0];
    EXPECT_EQ(r.samples, 3u);
    EXPECT_NEAR(*r.mean_m, 4.0, 1e-12);
    EXPECT_NEAR(*r.std_m, 1.0, 1e-12);  // sample std of 3, 4, 5
    EXPECT_NEAR(*r.rmse_m, std::sqrt((9.0 + 16.0 + 25.0) / 3.0), 1e-12);
    EXPECT_NEAR(*r.final_error_m, (4.0 + 5.0) / 2.0, 1e-12);  // each device's last
    EXPECT_NEAR(*r.first_location_s, 10.0, 1e-12);
    EXPECT_EQ(r.bound_samples, 2u);
    EXPECT_NEAR(*r.crlb_rms_m, std::sqrt((4.0 + 16.0) / 2.0), 1e-12);
    // The ratio pairs the RMSE of the samples that have a bound (3 and 5 m).
    EXPECT_NEAR(*r.crlb_ratio, std::sqrt((9.0 + 25.0) / 2.0) / std::sqrt(10.0), 1e-12);
    EXPECT_EQ(r.devices, (std::vector<std::string>{"a", "b"}));
    ASSERT_TRUE(r.est_enu_m);
    EXPECT_DOUBLE_EQ(r.est_enu_m->x(), 10.0);  // the latest sample, the first device at a tie

    const auto& none = m.rows[1];
    EXPECT_EQ(none.samples, 0u);
    EXPECT_FALSE(none.mean_m);
    EXPECT_FALSE(none.est_enu_m);

    const auto& o = m.overall;
    EXPECT_EQ(o.samples, 3u);
    EXPECT_EQ(o.located, 1u);
    EXPECT_EQ(o.aps, 2u);
    EXPECT_EQ(o.unknown_samples, 1u);
    EXPECT_NEAR(*o.ap_error_mean_m, 4.0, 1e-12);
    EXPECT_NEAR(*o.ap_error_std_m, 1.0, 1e-12);
    EXPECT_NEAR(*o.ap_error_max_m, 4.5, 1e-12);
    EXPECT_NEAR(*o.ap_crlb_m, std::sqrt(10.0), 1e-12);

    const json j = eval::to_json(r);
    EXPECT_EQ(j["bssid"], "02:5E:A0:01:00:01");
    EXPECT_TRUE(j["crlb_rms_m"].is_number());
    EXPECT_TRUE(eval::to_json(none)["est_enu_m"].is_null());
}

TEST(EvalAps, NoSamplesGiveNullFigures) {
    const auto m = eval::ap_metrics({}, {{"02:5E:A0:01:00:01", {1.0, 2.0, 3.0}}}, 0);
    const json o = eval::to_json(m.overall);
    EXPECT_TRUE(o["ap_error_mean_m"].is_null());
    EXPECT_TRUE(o["ap_crlb_ratio"].is_null());
    EXPECT_EQ(o["located"], 0);
}

TEST(EvalAps, ThesisTestOfLabel) {
    EXPECT_EQ(eval::thesis_test_of("single phone, test 3, GNSS time"), 3);
    EXPECT_EQ(eval::thesis_test_of("4 phones, Test 1, network time"), 1);
    EXPECT_EQ(eval::thesis_test_of("test 4"), 4);
    EXPECT_FALSE(eval::thesis_test_of("4 known APs, DWC clocks, GNSS time"));
    EXPECT_FALSE(eval::thesis_test_of("test 5"));
    EXPECT_FALSE(eval::thesis_test_of("test 12"));
    EXPECT_FALSE(eval::thesis_test_of("latest 2"));
}

TEST(EvalAps, BeaconSigmaFollowsTheScenario) {
    sim::Scenario s;
    s.wifi.gnss_time_sigma_ns = 6.0;
    s.wifi.network_time_sigma_ns = 58.7;
    s.wifi.time_reference = "gnss";
    EXPECT_NEAR(eval::beacon_range_sigma_m(s, 2412), kC_m_per_ns * std::sqrt(36.0 + 1.0 / 12.0), 1e-9);
    s.wifi.time_reference = "network";
    EXPECT_NEAR(eval::beacon_range_sigma_m(s, 2412), kC_m_per_ns * std::sqrt(58.7 * 58.7 + 1.0 / 12.0), 1e-9);
    s.error_model = sim::ErrorModel::Realistic;
    const double q = 1e6 / 12.0;
    EXPECT_NEAR(eval::beacon_range_sigma_m(s, 2412), kC_m_per_ns * std::sqrt(22000.0 * 22000.0 + 2 * q), 1e-6);
    EXPECT_NEAR(eval::beacon_range_sigma_m(s, 5180), kC_m_per_ns * std::sqrt(8000.0 * 8000.0 + 2 * q), 1e-6);
}

// Four APs on the corners of a 40 m square around the origin, at 1.2 m.
std::map<std::string, Eigen::Vector3d> square_of_aps() {
    return {{"A1", {-20, -20, 1.2}}, {"A2", {20, -20, 1.2}}, {"A3", {20, 20, 1.2}}, {"A4", {-20, 20, 1.2}}};
}

// Five beacons from each of them (one BSSID in lower case: matched regardless),
// sent 0.1 s apart from first_tx_s after the scenario's UTC start.
std::vector<eval::HeardBeacon> five_rounds_of_beacons(double first_tx_s = 0.0) {
    std::vector<eval::HeardBeacon> heard;
    for (int k = 0; k < 5; ++k) {
        const auto t_tx = hal::ap_tsf_from_ns(sim::Scenario{}.utc_start_ns + std::llround((first_tx_s + 0.1 * k) * 1e9));
        for (const char* b : {"a1", "A2", "A3", "A4"}) heard.push_back({b, 2412, false, t_tx});
    }
    return heard;
}

// Four APs on the corners of a square around the device at its height: the
// horizontal lines of sight sum to HᵀH = (n/2)·I per beacon round, so the
// horizontal RMSE bound is σ·√(2·2/(4n)) = σ/√n; the bias column decouples.
TEST(EvalAps, WifiFixBoundClosedForm) {
    sim::Scenario s;
    s.wifi.time_reference = "gnss";
    const double sigma = eval::beacon_range_sigma_m(s, 2412);
    const auto truth = square_of_aps();
    std::vector<eval::HeardBeacon> heard = five_rounds_of_beacons();
    heard.push_back({"FF", 2412, false, std::nullopt});  // unknown AP: no information
    const Eigen::Vector3d at(0, 0, 1.2);
    const auto toa = eval::wifi_fix_bound(heard, truth, at, s, false);
    const auto pr = eval::wifi_fix_bound(heard, truth, at, s, true);
    ASSERT_TRUE(toa && pr);
    EXPECT_NEAR(*toa, sigma / std::sqrt(5.0), 1e-9);
    EXPECT_NEAR(*pr, sigma / std::sqrt(5.0), 1e-9);
    // Off-centre the bias column costs information.
    const Eigen::Vector3d off(12, 3, 1.2);
    EXPECT_GT(*eval::wifi_fix_bound(heard, truth, off, s, true), *eval::wifi_fix_bound(heard, truth, off, s, false));
    // One AP cannot bound a 2D position.
    EXPECT_FALSE(eval::wifi_fix_bound({{"A1", 2412, false, std::nullopt}}, truth, at, s, false));
}

// UTC-synced AP clocks, set every second: each AP's five beacons share its
// clock's setting error, so they count as one row of σ²/5 + (c·σ_setting)²,
// not five rows; five that span a setting (at 1.024 s, ten 100 TU steps) are
// two independent rows, of two and three beacons.
TEST(EvalAps, WifiFixBoundWithSyncedApClocksAddsEachSettingsErrorOnce) {
    sim::Scenario s;
    s.wifi.time_reference = "gnss";
    s.wifi.ap_clock = "synced";
    s.wifi.ap_sync_sigma_ns = 6.0;
    s.wifi.ap_resync_s = 1.0;
    const double sigma = eval::beacon_range_sigma_m(s, 2412);
    const auto truth = square_of_aps();
    const auto heard = five_rounds_of_beacons();
    const auto bound = eval::wifi_fix_bound(heard, truth, Eigen::Vector3d(0, 0, 1.2), s, false);
    ASSERT_TRUE(bound);
    const double clock_m = 6.0 * kC_m_per_ns;
    EXPECT_NEAR(*bound, std::sqrt(sigma * sigma / 5.0 + clock_m * clock_m), 1e-9);
    // Four identical APs round the device: the horizontal RMSE is 1/√(Σ of one AP's row weights).
    const auto spanning = eval::wifi_fix_bound(five_rounds_of_beacons(0.85), truth, Eigen::Vector3d(0, 0, 1.2), s, false);
    ASSERT_TRUE(spanning);
    const double w = 1.0 / (sigma * sigma / 2.0 + clock_m * clock_m) + 1.0 / (sigma * sigma / 3.0 + clock_m * clock_m);
    EXPECT_NEAR(*spanning, 1.0 / std::sqrt(w), 1e-9);
    s.wifi.ap_clock = "free";
    EXPECT_NEAR(*eval::wifi_fix_bound(heard, truth, Eigen::Vector3d(0, 0, 1.2), s, false), sigma / std::sqrt(5.0),
                1e-9);
}

// APs all set to one reference clock (Net-time, 58.7 ns off UTC): the error is
// common to every beacon. Round the centre it moves no fix (the bias column is
// orthogonal to the position's), unlike four settings of their own; off the
// centre it costs, but less than a bias known to nothing.
TEST(EvalAps, WifiFixBoundWithOneReferenceClockSharesItsErrorAcrossAps) {
    sim::Scenario s;
    s.wifi.time_reference = "gnss";
    s.wifi.ap_clock = "synced";
    s.wifi.ap_sync_sigma_ns = 58.7;
    s.wifi.ap_sync_source = "reference-ap";
    const double sigma = eval::beacon_range_sigma_m(s, 2412);
    const auto truth = square_of_aps();
    const auto heard = five_rounds_of_beacons();
    const Eigen::Vector3d centre(0, 0, 1.2);
    EXPECT_NEAR(*eval::wifi_fix_bound(heard, truth, centre, s, false), sigma / std::sqrt(5.0), 1e-9);
    const Eigen::Vector3d off(12, 3, 1.2);
    const double shared = *eval::wifi_fix_bound(heard, truth, off, s, false);
    s.wifi.ap_sync_source = "utc";
    EXPECT_GT(*eval::wifi_fix_bound(heard, truth, centre, s, false), 2.0 * sigma);  // each AP its own 58.7 ns
    s.wifi.ap_clock = "free";
    EXPECT_GT(shared, *eval::wifi_fix_bound(heard, truth, off, s, false));
    EXPECT_LT(shared, *eval::wifi_fix_bound(heard, truth, off, s, true));
}

TEST(EvalThesis, RowsReadTheirTestRunAndCarryTheBound) {
    json e;
    e["overall"] = {{"std_m", 1.0}, {"crlb_rmse_m", 0.5}, {"crlb_ratio", 1.1}};
    e["by_module"]["wifi"] = {{"std_m", 4.0}, {"crlb_rmse_m", 2.0}, {"crlb_ratio", 1.4}};
    e["ap_overall"] = {{"ap_error_mean_m", 9.0}, {"ap_crlb_m", 3.0}, {"ap_crlb_ratio", 2.0}, {"samples", 10}};
    e["ap_final"] = {{"ap_error_mean_m", 9.5}, {"solved", 3}, {"aps", 4}, {"availability", 0.75}};
    e["wifi_tests"]["2"]["ap_overall"] = {{"ap_error_mean_m", 7.0}, {"ap_error_std_m", 0.5},
                                          {"ap_crlb_m", 1.5}, {"ap_crlb_ratio", 1.2}, {"samples", 3}};
    // The thesis's statistic: over the APs' final estimates, the std one of them missing.
    e["wifi_tests"]["2"]["ap_final"] = {{"ap_error_mean_m", 8.0}, {"ap_error_std_m", nullptr},
                                        {"solved", 1}, {"aps", 4}, {"availability", 0.25}};
    const std::vector<sim::ThesisRow> rows = {{"single phone, test 2, GNSS time", "ap_error_mean_m", 12.5},
                                              {"single phone, test 2, GNSS time", "ap_error_std_m", 4.6},
                                              {"single phone, test 3, GNSS time", "ap_error_mean_m", 6.3},
                                              {"4 known APs", "by_module.wifi.std_m", 5.2},
                                              {"4 known APs", "by_module.sils.std_m", 5.2}};
    const json t = eval::thesis_rows(rows, e);
    ASSERT_EQ(t.size(), rows.size());
    EXPECT_DOUBLE_EQ(t[0]["ours"].get<double>(), 8.0);
    EXPECT_DOUBLE_EQ(t[0]["located_only"].get<double>(), 7.0);
    EXPECT_DOUBLE_EQ(t[0]["within_run_std_m"].get<double>(), 0.5);
    EXPECT_DOUBLE_EQ(t[0]["availability"].get<double>(), 0.25);
    EXPECT_DOUBLE_EQ(t[0]["crlb"].get<double>(), 1.5);
    EXPECT_DOUBLE_EQ(t[0]["ratio"].get<double>(), 1.2);
    EXPECT_TRUE(t[1]["ours"].is_null());
    EXPECT_DOUBLE_EQ(t[2]["ours"].get<double>(), 9.5);  // no test-3 run: the main run
    EXPECT_DOUBLE_EQ(t[3]["ours"].get<double>(), 4.0);
    EXPECT_DOUBLE_EQ(t[3]["crlb"].get<double>(), 2.0);
    EXPECT_DOUBLE_EQ(t[3]["ratio"].get<double>(), 1.4);
    EXPECT_TRUE(t[4]["ours"].is_null());
    EXPECT_EQ(eval::resolve_metric(e, "ap_crlb_ratio").first.get<double>(), 2.0);
    EXPECT_EQ(eval::resolve_metric(e, "ap_error_mean_m").first.get<double>(), 9.5);
}

}  // namespace
}  // namespace seampos
