#include "tools/eval/eval_thesis.hpp"

#include <cmath>
#include <sstream>
#include <tuple>

#include "tools/eval/eval_aps.hpp"

namespace seampos::eval {

namespace {

std::vector<std::string> split_dots(const std::string& s) {
    std::vector<std::string> out;
    std::stringstream ss(s);
    std::string part;
    while (std::getline(ss, part, '.')) out.push_back(part);
    return out;
}

// An AP figure from an "ap_overall" object (eval_aps.hpp); `where` names the run.
std::pair<nlohmann::json, std::string> ap_metric(const nlohmann::json& overall, const std::string& metric,
                                                 const std::string& where) {
    if (!overall.is_object() || !overall.contains(metric)) return {nullptr, "unknown AP metric"};
    const auto& v = overall[metric];
    if (v.is_null()) return {nullptr, where + ": no AP located (no samples)"};
    return {v, where + ", over " + std::to_string(overall.value("samples", 0)) + " (device, AP, second) samples"};
}

// The evaluation a row reads: the Table 4-1 test run its label names, else the main run.
const nlohmann::json* ap_run_of(const nlohmann::json& evaluation, const std::string& label, std::string& where) {
    if (auto n = thesis_test_of(label)) {
        const std::string key = std::to_string(*n);
        if (evaluation.contains("wifi_tests")) {
            const auto& tests = evaluation.at("wifi_tests");
            if (tests.is_object() && tests.contains(key)) {
                where = "test " + key + " run";
                return &tests.at(key);
            }
        }
    }
    where = "main run";
    return &evaluation;
}

}  // namespace

const nlohmann::json* group_of(const nlohmann::json& evaluation, const std::string& metric) {
    const auto parts = split_dots(metric);
    if (parts.size() == 1) return evaluation.contains("overall") ? &evaluation["overall"] : nullptr;
    if (parts.size() != 3 || !evaluation.contains(parts[0]) || !evaluation[parts[0]].is_object()) return nullptr;
    const auto& g = evaluation[parts[0]];
    return g.contains(parts[1]) && g[parts[1]].is_object() ? &g[parts[1]] : nullptr;
}

std::pair<nlohmann::json, std::string> resolve_metric(const nlohmann::json& evaluation,
                                                      const std::string& metric) {
    if (metric.rfind("ap_", 0) == 0) {
        return ap_metric(evaluation.value("ap_overall", nlohmann::json::object()), metric, "main run");
    }
    const auto parts = split_dots(metric);
    const nlohmann::json* group = nullptr;
    std::string key;
    std::string where = "overall";
    if (parts.size() == 1) {
        group = &evaluation.at("overall");
        key = parts[0];
    } else if (parts.size() == 3 && evaluation.contains(parts[0]) && evaluation[parts[0]].is_object()) {
        where = parts[0] + "." + parts[1];
        const auto& g = evaluation[parts[0]];
        if (!g.contains(parts[1])) return {nullptr, "no group " + where + " in this evaluation"};
        group = &g[parts[1]];
        key = parts[2];
    } else {
        return {nullptr, "not a metric seampos eval computes"};
    }
    if (!group->contains(key)) return {nullptr, "not a metric seampos eval computes"};
    const auto& v = (*group)[key];
    if (v.is_null()) return {nullptr, where + " has no value for " + key + " (no fixes)"};
    return {v, where};
}

nlohmann::json thesis_rows(const std::vector<sim::ThesisRow>& rows, const nlohmann::json& evaluation) {
    auto out = nlohmann::json::array();
    for (const auto& r : rows) {
        nlohmann::json ours, crlb, ratio;
        std::string note;
        if (r.metric.rfind("ap_", 0) == 0) {
            std::string where;
            const auto* run = ap_run_of(evaluation, r.label, where);
            const auto& overall = run->value("ap_overall", nlohmann::json::object());
            std::tie(ours, note) = ap_metric(overall, r.metric, where);
            crlb = overall.value("ap_crlb_m", nlohmann::json(nullptr));
            ratio = overall.value("ap_crlb_ratio", nlohmann::json(nullptr));
        } else {
            std::tie(ours, note) = resolve_metric(evaluation, r.metric);
            if (const auto* g = group_of(evaluation, r.metric)) {
                crlb = g->value("crlb_rmse_m", nlohmann::json(nullptr));
                ratio = g->value("crlb_ratio", nlohmann::json(nullptr));
            }
        }
        out.push_back({{"label", r.label}, {"metric", r.metric}, {"thesis", r.value}, {"ours", ours},
                       {"crlb", crlb}, {"ratio", ratio}, {"note", note}});
    }
    return out;
}

}  // namespace seampos::eval
