// seampos eval on a short simulated Table 4-1 recording (4 APs, 2 phones,
// 90 s): per-AP rows, the Table 4-1 test runs the thesis rows ask for, and the
// AP error against the locator's Cramér-Rao bound.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <utility>
#include <vector>

#include "engine/wifi/chain.hpp"
#include "eval_support.hpp"
#include "tools/eval/eval.hpp"
#include "tools/sim/simulate.hpp"

namespace seampos {
namespace {

using nlohmann::json;

constexpr double kDuration_s = 90.0;

sim::Scenario short_table41() {
    sim::Scenario s = sim::load_scenario(sim::find_scenario("table4-1-four-gnss"));
    s.duration_s = kDuration_s;
    s.devices.resize(2);
    return s;
}

class EvalWifi : public ::testing::Test {
protected:
    static void SetUpTestSuite() {
        dir_ = new test::EvalTempDir;
        scenario_ = new sim::Scenario(short_table41());
        sim::simulate(*scenario_, {}, dir_->path() / "rec");
        evaluation_ = new json(eval::evaluate_recording(dir_->path() / "rec", {}));
    }
    static void TearDownTestSuite() {
        delete evaluation_;
        delete scenario_;
        delete dir_;
    }
    static test::EvalTempDir* dir_;
    static sim::Scenario* scenario_;
    static json* evaluation_;
};
test::EvalTempDir* EvalWifi::dir_ = nullptr;
sim::Scenario* EvalWifi::scenario_ = nullptr;
json* EvalWifi::evaluation_ = nullptr;

TEST_F(EvalWifi, EveryApHasARowAndEveryTestARun) {
    const json& e = *evaluation_;
    ASSERT_EQ(e["aps"].size(), scenario_->aps.size());
    for (std::size_t i = 0; i < scenario_->aps.size(); ++i) {
        EXPECT_EQ(e["aps"][i]["bssid"], scenario_->aps[i].bssid);
        EXPECT_TRUE(e["aps"][i].contains("crlb_rms_m"));
    }
    ASSERT_TRUE(e["wifi_tests"].is_object());
    for (const char* n : {"1", "2", "3", "4"}) {
        ASSERT_TRUE(e["wifi_tests"].contains(n)) << n;
        EXPECT_EQ(e["wifi_tests"][n]["config"]["test"], std::stoi(n));
        EXPECT_EQ(e["wifi_tests"][n]["aps"].size(), scenario_->aps.size());
    }
    // Test 1 keeps 3 references, test 2 replaces among 7 (engine::waploc_thesis_test).
    EXPECT_EQ(e["wifi_tests"]["1"]["config"]["max_references"], 3);
    EXPECT_EQ(e["wifi_tests"]["2"]["config"]["max_references"], 7);
    EXPECT_TRUE(e["wifi_config"]["test"].is_null());
    ASSERT_EQ(e["thesis"].size(), scenario_->thesis.size());
    for (const auto& r : e["thesis"]) EXPECT_NE(r["note"].get<std::string>().find("test "), std::string::npos);
}

// Every AP estimate, located or not: a located AP's seconds are among them
// (no FTM, no stored map here), and it is scored as the thesis's table is.
TEST_F(EvalWifi, EveryEstimateIsScoredBesideTheLocatedOnes) {
    const json& e = *evaluation_;
    std::vector<std::pair<std::string, const json*>> runs{{"main", &e}};
    for (const auto& [n, t] : e["wifi_tests"].items()) runs.emplace_back("test " + n, &t);
    for (const auto& [name, run] : runs) {
        ASSERT_TRUE(run->contains("ap_estimates_overall")) << name;
        const json& est = (*run)["ap_estimates_overall"];
        const json& loc = (*run)["ap_overall"];
        EXPECT_GE(est["samples"].get<int>(), loc["samples"].get<int>()) << name;
        EXPECT_GE(est["located"].get<int>(), loc["located"].get<int>()) << name;
        if (est["samples"].get<int>() > 0) {
            EXPECT_TRUE(est["ap_error_mean_m"].is_number()) << name;
        }
        std::printf("%s: every estimate %s m over %d samples; located %s m over %d\n", name.c_str(),
                    est["ap_error_mean_m"].dump().c_str(), est["samples"].get<int>(),
                    loc["ap_error_mean_m"].dump().c_str(), loc["samples"].get<int>());
    }
}

TEST_F(EvalWifi, ApsAreLocatedWithinALooseFactorOfTheBound) {
    const json& o = (*evaluation_)["ap_overall"];
    ASSERT_GT(o["located"].get<int>(), 0) << "no AP located: " << o.dump();
    ASSERT_TRUE(o["ap_crlb_m"].is_number());
    const double crlb = o["ap_crlb_m"].get<double>();
    EXPECT_GT(crlb, 0.0);
    EXPECT_TRUE(std::isfinite(crlb));
    const double rmse = o["ap_error_rmse_m"].get<double>();
    std::printf("table4-1 (2 phones, %.0f s): AP rmse %.3f m, crlb %.3f m, ratio %.3f, %d samples\n",
                kDuration_s, rmse, crlb, o["ap_crlb_ratio"].get<double>(), o["samples"].get<int>());
    EXPECT_LE(rmse, 3.0 * crlb);
    // Keep-first (tests 1 and 3) may keep three positions too close to locate
    // within max_located_sigma_m on this short two-phone walk (and test 3's
    // windows then hand nothing on); it must then say so.
    for (const auto& r : (*evaluation_)["thesis"]) {
        const auto& label = r["label"].get<std::string>();
        const bool keep_first = label.find("test 1") != std::string::npos || label.find("test 3") != std::string::npos;
        if (keep_first && !r["ours"].is_number()) {
            EXPECT_NE(r["note"].get<std::string>().find("no AP located"), std::string::npos) << r.dump();
        } else {
            EXPECT_TRUE(r["ours"].is_number()) << r.dump();
        }
    }
}

TEST_F(EvalWifi, ReportShowsTheApTables) {
    const std::string text = eval::format_report(*evaluation_);
    EXPECT_NE(text.find("access points (main run)"), std::string::npos);
    EXPECT_NE(text.find("test 4"), std::string::npos);
    EXPECT_NE(text.find(scenario_->aps[0].bssid), std::string::npos);
}

// --max-references sets the main run's locators only: the Table 4-1 test runs
// keep their presets, even the one the main run is (it is replayed apart then).
TEST(EvalWifiOptions, MaxReferencesOverridesTheMainRunOnly) {
    test::EvalTempDir dir;
    sim::Scenario s = short_table41();
    s.duration_s = 20.0;
    s.devices.resize(1);
    sim::simulate(s, {}, dir.path() / "rec");
    eval::EvalOptions options;
    options.wifi_test = 2;
    options.max_references = 4;
    const json e = eval::evaluate_recording(dir.path() / "rec", options);
    EXPECT_EQ(e["wifi_config"]["test"], 2);
    EXPECT_EQ(e["wifi_config"]["max_references"], 4);
    ASSERT_TRUE(e["wifi_tests"].contains("2"));
    EXPECT_EQ(e["wifi_tests"]["2"]["config"]["max_references"], 7);
    EXPECT_EQ(e["wifi_tests"]["1"]["config"]["max_references"], 3);
}

// The evaluation of the first duration_s of one phone's walk in a bundled scenario.
json evaluate_single(const char* scenario, double duration_s) {
    test::EvalTempDir dir;
    sim::Scenario s = sim::load_scenario(sim::find_scenario(scenario));
    s.duration_s = duration_s;
    sim::simulate(s, {}, dir.path() / "rec");
    return eval::evaluate_recording(dir.path() / "rec", {});
}

// ... past APs whose clocks are set to GNSS time every 10 s (Table 4-1 tests 3-4).
json evaluate_resynced_single(double duration_s) { return evaluate_single("table4-1-single-gnss-resynced", duration_s); }

// The evaluation of the first duration_s of one phone's walk, its engines
// configured with the scenario's generating model (--oracle-config).
json evaluate_single_oracle(const char* scenario, double duration_s) {
    test::EvalTempDir dir;
    sim::Scenario s = sim::load_scenario(sim::find_scenario(scenario));
    s.duration_s = duration_s;
    sim::simulate(s, {}, dir.path() / "rec");
    eval::EvalOptions options;
    options.oracle_config = true;
    return eval::evaluate_recording(dir.path() / "rec", options);
}

// As deployed, the engines know nothing of the recording's AP clocks: the
// shipped config/seampos.toml declares no AP synced, even where the
// simulator synced them to UTC.
TEST(EvalWifiOptions, EnginesAreConfiguredFromTheShippedFile) {
    const json e = evaluate_resynced_single(20.0);
    EXPECT_EQ(e["engine_config"]["source"], "shipped");
    EXPECT_EQ(e["engine_config"]["file"], "config/seampos.toml");
    EXPECT_EQ(e["wifi_config"]["synced_ap_sigma_ns"].get<double>(), 0.0);
    EXPECT_EQ(e["wifi_config"]["fix_error_correlation_s"].get<double>(),
              engine::ApLocatorConfig{}.fix_error_correlation_s);
}

// The oracle study writes the generating model in: the setting's error with
// the white-FM wander until the next setting (6 ns and 7.28 ns at 10 s), and
// the resync interval as the time constant.
TEST(EvalWifiOptions, OracleConfigWritesTheSyncedClocksModel) {
    const json e = evaluate_single_oracle("table4-1-single-gnss-resynced", 20.0);
    EXPECT_EQ(e["engine_config"]["source"], "oracle");
    const double want = std::hypot(6.0, std::sqrt(1.06e-17 / 2.0 * 10.0) * 1e9);
    EXPECT_NEAR(e["wifi_config"]["synced_ap_sigma_ns"].get<double>(), want, 1e-6);
    for (const char* t : {"3", "4"}) {
        ASSERT_TRUE(e["wifi_tests"].contains(t)) << t;
        EXPECT_NEAR(e["wifi_tests"][t]["config"]["synced_ap_sigma_ns"].get<double>(), want, 1e-6) << t;
        EXPECT_EQ(e["wifi_tests"][t]["config"]["synced_ap_correlation_s"].get<double>(), 10.0) << t;
    }
}

// Net-time under the oracle: APs set every 10 s to one reference clock copy
// its static offset from UTC and its drift, so they are a clock set once, to
// the reference's 58.7 ns; they copy it every 10 s to 1 ns; copied once, at 0 s.
TEST(EvalWifiOptions, OracleConfigTakesOneNetworkReferenceAsAClockSetOnce) {
    const json e = evaluate_single_oracle("table4-1-single-network-resynced", 20.0);
    EXPECT_DOUBLE_EQ(e["wifi_config"]["synced_ap_sigma_ns"].get<double>(), 58.7);
    for (const char* t : {"3", "4"}) {
        ASSERT_TRUE(e["wifi_tests"].contains(t)) << t;
        EXPECT_DOUBLE_EQ(e["wifi_tests"][t]["config"]["synced_ap_sigma_ns"].get<double>(), 58.7) << t;
        EXPECT_EQ(e["wifi_tests"][t]["config"]["synced_ap_correlation_s"].get<double>(), 0.0) << t;
        EXPECT_TRUE(e["wifi_tests"][t]["config"]["synced_ap_shared_reference"].get<bool>()) << t;
        EXPECT_DOUBLE_EQ(e["wifi_tests"][t]["config"]["synced_ap_reference_sigma_ns"].get<double>(), 1.0) << t;
        EXPECT_DOUBLE_EQ(e["wifi_tests"][t]["config"]["synced_ap_copy_interval_s"].get<double>(), 10.0) << t;
    }
    const json once = evaluate_single_oracle("table4-1-single-network-synced", 20.0);
    EXPECT_DOUBLE_EQ(once["wifi_config"]["synced_ap_copy_interval_s"].get<double>(), 0.0);
}

// A located AP's bound is that of the locator state that placed it. Test 3's
// keep-first window places the four APs at about 160 s, and the window
// restarts 30 s later with nothing handed on; the record keeps its location,
// and the fresh window's bound (hundreds of metres) is not that location's.
// Under the oracle study, whose engines know the clocks are synced: as
// deployed (nothing synced) keep-first's three references locate nothing here.
TEST(EvalWifiOptions, ALocationKeepsTheBoundOfTheStateThatPlacedIt) {
    const json e = evaluate_single_oracle("table4-1-single-gnss-resynced", 230.0);
    const json& aps = e["wifi_tests"]["3"]["aps"];
    int located = 0;
    for (const auto& ap : aps) {
        if (ap["samples"].get<int>() == 0) continue;
        ++located;
        ASSERT_TRUE(ap["crlb_rms_m"].is_number()) << ap["bssid"];
        EXPECT_LT(ap["crlb_rms_m"].get<double>(), engine::WifiChainConfig{}.max_located_sigma_m) << ap["bssid"];
        EXPECT_EQ(ap["bound_samples"], ap["samples"]) << ap["bssid"];
    }
    EXPECT_GE(located, 3);
}

TEST_F(EvalWifi, FreeRunningApClocksAreNotTakenAsSynced) {
    EXPECT_EQ((*evaluation_)["wifi_config"]["synced_ap_sigma_ns"].get<double>(), 0.0);
}

}  // namespace
}  // namespace seampos
