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

// An AP figure as the thesis computes it: over every AP's final estimate
// ("ap_final"), located or not.
std::pair<nlohmann::json, std::string> ap_final_metric(const nlohmann::json& final_, const std::string& metric,
                                                       const std::string& where) {
    if (!final_.is_object() || !final_.contains(metric)) return {nullptr, "unknown AP metric"};
    const auto& v = final_[metric];
    if (v.is_null()) return {nullptr, where + ": no AP estimate"};
    return {v, where + ", over the final estimates of " + std::to_string(final_.value("solved", 0)) + " of " +
                   std::to_string(final_.value("aps", 0)) + " APs"};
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
        // The thesis's statistics (final estimates, all APs) where ap_final has
        // them; the bound and sample figures are ap_overall's.
        const auto& final_ = evaluation.value("ap_final", nlohmann::json::object());
        if (final_.contains(metric)) return ap_final_metric(final_, metric, "main run");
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
        nlohmann::json extra = nlohmann::json::object();
        std::string note;
        if (r.metric.rfind("ap_", 0) == 0) {
            std::string where;
            const auto* run = ap_run_of(evaluation, r.label, where);
            const auto& overall = run->value("ap_overall", nlohmann::json::object());
            const auto& final_ = run->value("ap_final", nlohmann::json::object());
            std::tie(ours, note) = ap_final_metric(final_, r.metric, where);
            crlb = overall.value("ap_crlb_m", nlohmann::json(nullptr));
            ratio = overall.value("ap_crlb_ratio", nlohmann::json(nullptr));
            // Beside the thesis's statistic: the APs that count as located,
            // scored over (device, AP, second) samples, and that std within the run.
            extra = {{"availability", final_.value("availability", nlohmann::json(nullptr))},
                     {"located_only", ap_metric(overall, r.metric, where).first},
                     {"within_run_std_m", overall.value("ap_error_std_m", nlohmann::json(nullptr))}};
        } else {
            std::tie(ours, note) = resolve_metric(evaluation, r.metric);
            if (const auto* g = group_of(evaluation, r.metric)) {
                crlb = g->value("crlb_rmse_m", nlohmann::json(nullptr));
                ratio = g->value("crlb_ratio", nlohmann::json(nullptr));
            }
        }
        nlohmann::json row = {{"label", r.label}, {"metric", r.metric}, {"thesis", r.value}, {"ours", ours},
                              {"crlb", crlb}, {"ratio", ratio}, {"note", note}};
        row.update(extra);
        out.push_back(std::move(row));
    }
    return out;
}

}  // namespace seampos::eval
