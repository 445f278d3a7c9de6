#include "tools/eval/eval_metrics.hpp"

#include <algorithm>
#include <cmath>
#include <map>

namespace seampos::eval {

std::optional<double> percentile(std::vector<double> values, double p) {
    if (values.empty()) return std::nullopt;
    std::sort(values.begin(), values.end());
    const double h = std::clamp(p, 0.0, 1.0) * static_cast<double>(values.size() - 1);
    const auto lo = static_cast<std::size_t>(std::floor(h));
    const std::size_t hi = std::min(lo + 1, values.size() - 1);
    return values[lo] + (h - static_cast<double>(lo)) * (values[hi] - values[lo]);
}

namespace {

void error_figures(const std::vector<const ScoredFix*>& fixes, GroupMetrics& m) {
    if (fixes.empty()) return;
    std::vector<double> r;
    double sum = 0.0, sum2 = 0.0;
    for (const auto* f : fixes) {
        r.push_back(f->error_m);
        sum += f->error_m;
        sum2 += f->error_m * f->error_m;
    }
    const double n = static_cast<double>(r.size());
    m.rmse_m = std::sqrt(sum2 / n);
    m.mean_m = sum / n;
    // Sample standard deviation of the error distance (the thesis's "stability").
    double dev2 = 0.0;
    for (double x : r) dev2 += (x - *m.mean_m) * (x - *m.mean_m);
    m.std_m = r.size() > 1 ? std::sqrt(dev2 / (n - 1.0)) : 0.0;
    m.cep50_m = percentile(r, 0.50);
    m.cep95_m = percentile(std::move(r), 0.95);
}

void bound_and_nees(const std::vector<const ScoredFix*>& fixes, GroupMetrics& m) {
    double crlb2 = 0.0, err2 = 0.0, nees = 0.0;
    for (const auto* f : fixes) {
        if (f->crlb_m) {
            ++m.crlb_fixes;
            crlb2 += *f->crlb_m * *f->crlb_m;
            err2 += f->error_m * f->error_m;  // RMSE over the same fixes as the bound
        }
        if (f->nees) {
            ++m.nees_fixes;
            nees += *f->nees;
        }
    }
    if (m.crlb_fixes > 0) {
        const double n = static_cast<double>(m.crlb_fixes);
        m.crlb_rmse_m = std::sqrt(crlb2 / n);
        if (*m.crlb_rmse_m > 0.0) m.crlb_ratio = std::sqrt(err2 / n) / *m.crlb_rmse_m;
    }
    if (m.nees_fixes > 0) {
        m.nees = nees / static_cast<double>(m.nees_fixes);
        m.nees_per_dof = *m.nees / 2.0;
    }
}

// An epoch is covered when one of the device's fixes lies in [t − P/2, t + P/2).
// TTFF per device: its first fix minus its first epoch (not below 0); the group's is the mean.
void availability(const std::vector<const ScoredFix*>& fixes, const std::vector<const GridEpoch*>& epochs,
                  std::int64_t period_ns, GroupMetrics& m) {
    std::map<std::string, std::vector<std::int64_t>> times;
    for (const auto* f : fixes) times[f->device].push_back(f->t_ns);
    for (auto& [id, t] : times) std::sort(t.begin(), t.end());
    std::map<std::string, std::int64_t> first_epoch;
    for (const auto* e : epochs) {
        first_epoch.emplace(e->device, e->t_ns);  // epochs come in time order per device
        const auto it = times.find(e->device);
        if (it == times.end()) continue;
        const auto lo = std::lower_bound(it->second.begin(), it->second.end(), e->t_ns - period_ns / 2);
        if (lo != it->second.end() && *lo < e->t_ns + (period_ns - period_ns / 2)) ++m.covered;
    }
    if (m.epochs > 0) m.availability = static_cast<double>(m.covered) / static_cast<double>(m.epochs);
    double ttff = 0.0;
    int devices = 0;
    for (const auto& [id, t0] : first_epoch) {
        const auto it = times.find(id);
        if (it == times.end()) continue;
        ttff += static_cast<double>(std::max<std::int64_t>(0, it->second.front() - t0)) * 1e-9;
        ++devices;
    }
    if (devices > 0) m.ttff_s = ttff / devices;
}

}  // namespace

GroupMetrics compute_metrics(const std::vector<const ScoredFix*>& fixes,
                             const std::vector<const GridEpoch*>& epochs, std::int64_t period_ns) {
    GroupMetrics m;
    m.fixes = fixes.size();
    m.epochs = epochs.size();
    error_figures(fixes, m);
    bound_and_nees(fixes, m);
    availability(fixes, epochs, period_ns, m);
    return m;
}

nlohmann::json to_json(const GroupMetrics& m) {
    auto opt = [](const std::optional<double>& v) -> nlohmann::json {
        return v && std::isfinite(*v) ? nlohmann::json(*v) : nlohmann::json(nullptr);
    };
    return {{"rmse_m", opt(m.rmse_m)}, {"mean_m", opt(m.mean_m)}, {"std_m", opt(m.std_m)},
            {"cep50_m", opt(m.cep50_m)}, {"cep95_m", opt(m.cep95_m)},
            {"availability", opt(m.availability)}, {"ttff_s", opt(m.ttff_s)},
            {"crlb_rmse_m", opt(m.crlb_rmse_m)}, {"crlb_ratio", opt(m.crlb_ratio)},
            {"crlb_fixes", m.crlb_fixes}, {"nees", opt(m.nees)}, {"nees_per_dof", opt(m.nees_per_dof)},
            {"nees_fixes", m.nees_fixes}, {"epochs", m.epochs}, {"covered", m.covered},
            {"fixes", m.fixes}};
}

}  // namespace seampos::eval
