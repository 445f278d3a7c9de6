#include "tools/eval/eval_truth.hpp"

#include <algorithm>
#include <charconv>
#include <fstream>
#include <sstream>

namespace seampos::eval {

namespace fs = std::filesystem;
using drivers::replay::RecordingError;
using drivers::replay::TruthRow;

DeviceTruth::DeviceTruth(std::vector<TruthSample> rows) : rows_(std::move(rows)) {
    std::stable_sort(rows_.begin(), rows_.end(),
                     [](const TruthSample& a, const TruthSample& b) { return a.row.t < b.row.t; });
    for (auto& r : rows_) {
        if (r.zone.empty()) r.zone = kUnknownZone;
    }
}

std::int64_t DeviceTruth::first_ns() const { return hal::to_ns(rows_.front().row.t); }
std::int64_t DeviceTruth::last_ns() const { return hal::to_ns(rows_.back().row.t); }

std::size_t DeviceTruth::index_at_or_before(std::int64_t t_ns) const {
    const auto it = std::upper_bound(rows_.begin(), rows_.end(), t_ns,
                                     [](std::int64_t t, const TruthSample& r) { return t < hal::to_ns(r.row.t); });
    return it == rows_.begin() ? 0 : static_cast<std::size_t>(it - rows_.begin()) - 1;
}

std::optional<Eigen::Vector2d> DeviceTruth::at(std::int64_t t_ns) const {
    if (rows_.empty() || t_ns < first_ns() || t_ns > last_ns()) return std::nullopt;
    const std::size_t i = index_at_or_before(t_ns);
    const TruthRow& a = rows_[i].row;
    const Eigen::Vector2d pa(a.east_m, a.north_m);
    if (i + 1 >= rows_.size() || hal::to_ns(a.t) == t_ns) return pa;
    const TruthRow& b = rows_[i + 1].row;
    const double span = static_cast<double>(hal::to_ns(b.t) - hal::to_ns(a.t));
    const double w = span > 0.0 ? static_cast<double>(t_ns - hal::to_ns(a.t)) / span : 0.0;
    return pa + w * (Eigen::Vector2d(b.east_m, b.north_m) - pa);
}

double DeviceTruth::up_at(std::int64_t t_ns) const { return rows_[index_at_or_before(t_ns)].row.up_m; }

const std::string& DeviceTruth::zone_at(std::int64_t t_ns) const {
    return rows_[index_at_or_before(t_ns)].zone;
}

std::map<std::string, DeviceTruth> read_truth(const fs::path& file) {
    drivers::replay::ReadReport report;
    std::vector<std::string> zones;
    auto rows = drivers::replay::read_truth_csv(file, report, &zones);
    std::map<std::string, std::vector<TruthSample>> by_device;
    for (std::size_t i = 0; i < rows.size(); ++i) {
        by_device[rows[i].device].push_back({std::move(rows[i]), std::move(zones[i])});
    }
    if (by_device.empty()) throw RecordingError(file.string() + ": no truth rows to score against");
    std::map<std::string, DeviceTruth> out;
    for (auto& [id, samples] : by_device) out.emplace(id, DeviceTruth(std::move(samples)));
    return out;
}

std::vector<GridEpoch> epoch_grid(const std::map<std::string, DeviceTruth>& truth, std::int64_t period_ns) {
    std::vector<GridEpoch> out;
    if (period_ns <= 0) return out;
    for (const auto& [id, t] : truth) {
        for (std::int64_t ts = t.first_ns(); ts <= t.last_ns(); ts += period_ns) {
            out.push_back({id, ts, t.zone_at(ts)});
        }
    }
    return out;
}

namespace {

std::vector<std::string> split(const std::string& line) {
    std::vector<std::string> out;
    std::stringstream ss(line);
    std::string f;
    while (std::getline(ss, f, ',')) out.push_back(f);
    if (!out.empty() && !out.back().empty() && out.back().back() == '\r') out.back().pop_back();
    return out;
}

double number_or_zero(const std::vector<std::string>& f, std::optional<std::size_t> col) {
    if (!col || *col >= f.size()) return 0.0;
    double v = 0.0;
    const auto& s = f[*col];
    std::from_chars(s.data(), s.data() + s.size(), v);
    return v;
}

}  // namespace

std::vector<ApTruth> read_aps(const fs::path& file) {
    std::ifstream in(file);
    if (!in) throw RecordingError(file.string() + ": cannot open");
    std::string line;
    if (!std::getline(in, line)) return {};
    const auto header = split(line);
    auto col = [&](const char* name) -> std::optional<std::size_t> {
        const auto it = std::find(header.begin(), header.end(), name);
        if (it == header.end()) return std::nullopt;
        return static_cast<std::size_t>(it - header.begin());
    };
    const auto bssid = col("bssid");
    if (!bssid) throw RecordingError(file.string() + ":1: header lacks column \"bssid\"");
    const auto e = col("east_m"), n = col("north_m"), u = col("up_m");
    std::vector<ApTruth> out;
    while (std::getline(in, line)) {
        const auto f = split(line);
        if (f.size() <= *bssid || f[*bssid].empty()) continue;
        out.push_back({f[*bssid], {number_or_zero(f, e), number_or_zero(f, n), number_or_zero(f, u)}});
    }
    return out;
}

}  // namespace seampos::eval
