// seampos eval configures its engines as a deployed daemon: from a config file
// only. Proven black-box: rewriting the generating parameters in a
// recording's scenario.toml, its data untouched, changes no estimate (only the
// truth-side bounds, which are computed from the world's model).
#include <gtest/gtest.h>

#include <regex>
#include <string>

#include "eval_support.hpp"
#include "tools/eval/eval.hpp"
#include "tools/sim/simulate.hpp"

namespace seampos {
namespace {

using nlohmann::json;

// The evaluation without what legitimately depends on the world's model (the
// bounds) or on the wall clock: every estimate, error and NEES stays.
json estimates_only(json j) {
    if (j.is_object()) {
        json out = json::object();
        for (auto& [key, value] : j.items()) {
            if (key.find("crlb") != std::string::npos || key.find("bound") != std::string::npos) continue;
            if (key == "scenario" || key == "run") continue;
            out[key] = estimates_only(value);
        }
        return out;
    }
    if (j.is_array()) {
        json out = json::array();
        for (auto& v : j) out.push_back(estimates_only(v));
        return out;
    }
    return j;
}

std::string replace_line(const std::string& text, const std::string& key, const std::string& value) {
    const std::regex line("(^|\\n)" + key + " = [^\\n]*");
    EXPECT_TRUE(std::regex_search(text, line)) << key;
    return std::regex_replace(text, line, "$1" + key + " = " + value);
}

// The generating parameters a matched engine would read: AP clock noise,
// resync period, sync sigma, the GNSS error's correlation time.
void rewrite_generating_model(const std::filesystem::path& scenario_toml) {
    std::string text = test::slurp(scenario_toml);
    text = replace_line(text, "ap_resync_s", "37");
    text = replace_line(text, "ap_sync_sigma_ns", "3.5");
    text = replace_line(text, "clock_noise_scale", "2.5e-05");
    text = replace_line(text, "uere_m", "1.5\ntau_s = 95.0");
    test::write_text(scenario_toml, text);
}

json evaluate(const std::filesystem::path& rec, bool oracle) {
    eval::EvalOptions options;
    options.series = true;
    options.oracle_config = oracle;
    return eval::evaluate_recording(rec, options);
}

class EvalConfiguredAsDeployed : public ::testing::Test {
protected:
    static void SetUpTestSuite() {
        dir_ = new test::EvalTempDir;
        sim::Scenario s = sim::load_scenario(sim::find_scenario("table4-1-single-network-resynced"));
        s.duration_s = 150.0;
        sim::simulate(s, {}, dir_->path() / "rec");
        as_recorded_ = new json(evaluate(dir_->path() / "rec", false));
        oracle_as_recorded_ = new json(evaluate(dir_->path() / "rec", true));
        rewrite_generating_model(dir_->path() / "rec" / sim::kScenarioCopy);
        rewritten_ = new json(evaluate(dir_->path() / "rec", false));
        oracle_rewritten_ = new json(evaluate(dir_->path() / "rec", true));
    }
    static void TearDownTestSuite() {
        delete as_recorded_;
        delete oracle_as_recorded_;
        delete rewritten_;
        delete oracle_rewritten_;
        delete dir_;
    }
    static test::EvalTempDir* dir_;
    static json* as_recorded_;
    static json* oracle_as_recorded_;
    static json* rewritten_;
    static json* oracle_rewritten_;
};
test::EvalTempDir* EvalConfiguredAsDeployed::dir_ = nullptr;
json* EvalConfiguredAsDeployed::as_recorded_ = nullptr;
json* EvalConfiguredAsDeployed::oracle_as_recorded_ = nullptr;
json* EvalConfiguredAsDeployed::rewritten_ = nullptr;
json* EvalConfiguredAsDeployed::oracle_rewritten_ = nullptr;

TEST_F(EvalConfiguredAsDeployed, TheRunHasEstimatesToCompare) {
    int solved = 0;
    for (const auto& ap : (*as_recorded_)["series"]["aps"]) solved += ap["est_enu_m"].is_array() ? 1 : 0;
    EXPECT_GE(solved, 1);
    EXPECT_GT((*as_recorded_)["overall"]["fixes"].get<int>(), 0);
}

TEST_F(EvalConfiguredAsDeployed, RewritingTheGeneratingModelChangesNoEstimate) {
    EXPECT_EQ(estimates_only(*as_recorded_), estimates_only(*rewritten_));
}

// The same rewrite reaches an engine that is told the model: the comparison
// above could fail.
TEST_F(EvalConfiguredAsDeployed, TheOracleStudyReadsTheRewrittenModel) {
    EXPECT_EQ((*oracle_rewritten_)["engine_config"]["source"], "oracle");
    EXPECT_EQ((*oracle_rewritten_)["wifi_config"]["fix_error_correlation_s"].get<double>(), 95.0);
    EXPECT_NE(estimates_only(*oracle_as_recorded_), estimates_only(*oracle_rewritten_));
}

}  // namespace
}  // namespace seampos
