// The scenario's thesis table beside our figures: each scenario.thesis row
// {label, metric, value} becomes {"label", "metric", "thesis", "ours", "note"}.
#pragma once

#include <vector>

#include <nlohmann/json.hpp>

#include "tools/sim/scenario.hpp"

namespace seampos::eval {

// Our figure for a metric name (docs/eval.md "thesis rows"): "rmse_m" and the
// other group keys read `overall`; "by_zone.3-walls.rmse_m" reads that group;
// "ap_error_mean_m" / "ap_error_std_m" / "ap_error_rmse_m" / "ap_error_max_m" /
// "ap_crlb_m" / "ap_crlb_ratio" read the main run's "ap_overall".
// Returns {value or null, note}.
std::pair<nlohmann::json, std::string> resolve_metric(const nlohmann::json& evaluation,
                                                      const std::string& metric);

// The group a metric name reads (overall for a bare key), or nullptr.
const nlohmann::json* group_of(const nlohmann::json& evaluation, const std::string& metric);

// Rows {"label", "metric", "thesis", "ours", "crlb", "ratio", "note"}: an AP
// metric of a row whose label names "test N" reads wifi_tests["N"]; crlb and
// ratio are that run's ap_crlb_m / ap_crlb_ratio, or for a group metric the
// group's crlb_rmse_m / crlb_ratio.
nlohmann::json thesis_rows(const std::vector<sim::ThesisRow>& rows, const nlohmann::json& evaluation);

}  // namespace seampos::eval
