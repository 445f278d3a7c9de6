#include "tools/eval/eval_thesis.hpp"

#include <cmath>
#include <sstream>

namespace seampos::eval {

namespace {

std::vector<std::string> split_dots(const std::string& s) {
    std::vector<std::string> out;
    std::stringstream ss(s);
    std::string part;
    while (std::getline(ss, part, '.')) out.push_back(part);
    return out;
}

std::pair<nlohmann::json, std::string> ap_metric(const nlohmann::json& aps, const std::string& metric) {
    std::vector<double> e;
    for (const auto& ap : aps) {
        if (ap.contains("error_m") && ap["error_m"].is_number()) e.push_back(ap["error_m"].get<double>());
    }
    if (e.empty()) return {nullptr, "no AP position estimates (the waploc AP map is not built yet)"};
    double sum = 0.0, max = 0.0;
    for (double x : e) { sum += x; max = std::max(max, x); }
    const double mean = sum / static_cast<double>(e.size());
    double dev2 = 0.0;
    for (double x : e) dev2 += (x - mean) * (x - mean);
    const double stdev = e.size() > 1 ? std::sqrt(dev2 / static_cast<double>(e.size() - 1)) : 0.0;
    if (metric == "ap_error_mean_m") return {mean, "mean over APs"};
    if (metric == "ap_error_std_m") return {stdev, "sample std over APs"};
    if (metric == "ap_error_max_m") return {max, "worst AP"};
    return {nullptr, "unknown AP metric"};
}

}  // namespace

std::pair<nlohmann::json, std::string> resolve_metric(const nlohmann::json& evaluation,
                                                      const std::string& metric) {
    if (metric.rfind("ap_", 0) == 0) return ap_metric(evaluation.value("aps", nlohmann::json::array()), metric);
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
        auto [ours, note] = resolve_metric(evaluation, r.metric);
        out.push_back({{"label", r.label}, {"metric", r.metric}, {"thesis", r.value},
                       {"ours", ours}, {"note", note}});
    }
    return out;
}

}  // namespace seampos::eval
