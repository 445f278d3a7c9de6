// Accuracy figures of a group of scored fixes (docs/eval.md defines each):
// RMSE, mean, std, CEP50/95, availability, TTFF, NEES and the Cramér-Rao bound.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "tools/eval/eval_truth.hpp"

namespace seampos::eval {

// One engine fix against truth at its own UTC time (horizontal only).
struct ScoredFix {
    std::string device;
    std::int64_t t_ns = 0;          // UTC
    std::string source;             // engine::to_string(Fix.source)
    std::string zone;               // truth's zone at t_ns
    double east_m = 0.0;            // the fix
    double north_m = 0.0;
    double error_east_m = 0.0;      // fix − truth
    double error_north_m = 0.0;
    double error_m = 0.0;           // horizontal distance to truth
    double eph_m = 0.0;             // the fix's published 95% horizontal radius
    std::optional<double> nees;     // eᵀ P⁻¹ e with P the fix's horizontal covariance
    std::optional<double> crlb_m;   // the bound on this epoch's horizontal RMSE
};

struct GroupMetrics {
    std::size_t fixes = 0;   // scored fixes in the group
    std::size_t epochs = 0;  // grid epochs of the group
    std::size_t covered = 0; // of them, with a fix within half a period
    std::optional<double> rmse_m, mean_m, std_m, cep50_m, cep95_m;
    std::optional<double> availability, ttff_s;
    std::optional<double> crlb_rmse_m, crlb_ratio;  // over the fixes that have a bound
    std::size_t crlb_fixes = 0;
    std::optional<double> nees, nees_per_dof;
    std::size_t nees_fixes = 0;
};

// Linear interpolation between order statistics (Hyndman-Fan type 7, numpy's
// default); p in [0, 1]. Empty for no values.
std::optional<double> percentile(std::vector<double> values, double p);

// `epochs` and `fixes` are the group's own (already filtered); period_ns the grid's.
GroupMetrics compute_metrics(const std::vector<const ScoredFix*>& fixes,
                             const std::vector<const GridEpoch*>& epochs, std::int64_t period_ns);

nlohmann::json to_json(const GroupMetrics& m);

}  // namespace seampos::eval
