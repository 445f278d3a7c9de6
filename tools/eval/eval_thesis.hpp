// The scenario's thesis table beside our figures: each scenario.thesis row
// {label, metric, value} becomes {"label", "metric", "thesis", "ours", "note"}.
#pragma once

#include <vector>

#include <nlohmann/json.hpp>

#include "tools/sim/scenario.hpp"

namespace seampos::eval {

// Our figure for a metric name (docs/eval.md "thesis rows"): "rmse_m" and the
// other group keys read `overall`; "by_zone.3-walls.rmse_m" reads that group;
// "ap_error_mean_m" / "ap_error_std_m" / "ap_error_max_m" read the AP errors.
// Returns {value or null, note}.
std::pair<nlohmann::json, std::string> resolve_metric(const nlohmann::json& evaluation,
                                                      const std::string& metric);

nlohmann::json thesis_rows(const std::vector<sim::ThesisRow>& rows, const nlohmann::json& evaluation);

}  // namespace seampos::eval
