// evaluate_recording: replay, score, group, and assemble the JSON of eval.hpp.
#include "tools/eval/eval.hpp"

#include <chrono>
#include <cmath>
#include <memory>
#include <set>

#include "tools/eval/eval_metrics.hpp"
#include "tools/eval/eval_replay.hpp"
#include "tools/eval/eval_score.hpp"
#include "tools/eval/eval_thesis.hpp"
#include "tools/eval/eval_truth.hpp"
#include "tools/sim/scenario.hpp"

namespace seampos::eval {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr std::int64_t kDefaultGnssPeriod_ns = hal::kNsPerSecond;  // without a scenario: 1 Hz

struct Inputs {
    drivers::replay::Manifest manifest;
    std::optional<sim::Scenario> scenario;
    std::map<std::string, DeviceTruth> truth;
    std::vector<ApTruth> aps;
    std::int64_t period_ns = kDefaultGnssPeriod_ns;
    NoiseModel noise;
};

Inputs read_inputs(const fs::path& dir) {
    Inputs in;
    in.manifest = drivers::replay::read_manifest(dir);
    if (!in.manifest.truth) {
        throw drivers::replay::RecordingError((dir / drivers::replay::kManifestFile).string() +
                                              ": names no truth file; nothing to score against");
    }
    in.truth = read_truth(dir / *in.manifest.truth);
    if (in.manifest.aps && fs::exists(dir / *in.manifest.aps)) in.aps = read_aps(dir / *in.manifest.aps);
    const fs::path copy = dir / sim::kScenarioCopy;
    if (fs::exists(copy)) {
        in.scenario = sim::load_scenario(copy);
        if (in.scenario->gnss.rate_hz > 0.0) {
            in.period_ns = std::llround(1e9 / in.scenario->gnss.rate_hz);
        }
        in.noise.world = std::make_shared<const sim::World>(*in.scenario, in.scenario->seed);
        in.noise.error_model = in.scenario->error_model;
    }
    return in;
}

template <class Pred>
json group(const std::vector<ScoredFix>& fixes, const std::vector<GridEpoch>& epochs,
           std::int64_t period_ns, Pred&& fix_in, auto&& epoch_in) {
    std::vector<const ScoredFix*> f;
    std::vector<const GridEpoch*> e;
    for (const auto& x : fixes) if (fix_in(x)) f.push_back(&x);
    for (const auto& x : epochs) if (epoch_in(x)) e.push_back(&x);
    return to_json(compute_metrics(f, e, period_ns));
}

json groups(const std::vector<ScoredFix>& fixes, const std::vector<GridEpoch>& epochs,
            const Inputs& in, const EvalOptions& options, json& out) {
    const auto all = [](const auto&) { return true; };
    out["overall"] = group(fixes, epochs, in.period_ns, all, all);
    std::set<std::string> modules(options.modules.begin(), options.modules.end());
    std::set<std::string> zones;
    std::set<std::string> devices;
    for (const auto& f : fixes) { modules.insert(f.source); zones.insert(f.zone); }
    for (const auto& e : epochs) { zones.insert(e.zone); devices.insert(e.device); }
    for (const auto& d : in.manifest.devices) devices.insert(d.id);
    for (const auto& m : modules) {
        out["by_module"][m] = group(fixes, epochs, in.period_ns, [&](const ScoredFix& f) { return f.source == m; }, all);
    }
    for (const auto& z : zones) {
        out["by_zone"][z] = group(fixes, epochs, in.period_ns, [&](const ScoredFix& f) { return f.zone == z; },
                                  [&](const GridEpoch& e) { return e.zone == z; });
    }
    for (const auto& d : devices) {
        out["by_device"][d] = group(fixes, epochs, in.period_ns, [&](const ScoredFix& f) { return f.device == d; },
                                    [&](const GridEpoch& e) { return e.device == d; });
    }
    for (const char* k : {"by_module", "by_zone", "by_device"}) {
        if (!out.contains(k)) out[k] = json::object();
    }
    return out;
}

json scenario_json(const Inputs& in, const fs::path& dir) {
    json s;
    if (in.scenario) {
        s = {{"name", in.scenario->name}, {"title", in.scenario->title},
             {"reproduces", in.scenario->reproduces}, {"file", sim::kScenarioCopy}};
    } else {
        s = {{"name", fs::absolute(dir).lexically_normal().filename().string()}, {"title", nullptr},
             {"reproduces", nullptr}, {"file", nullptr}};
    }
    s["devices"] = json::array();
    for (const auto& d : in.manifest.devices) s["devices"].push_back(d.id);
    s["gnss_period_s"] = static_cast<double>(in.period_ns) * 1e-9;
    return s;
}

json aps_json(const Inputs& in) {
    json out = json::array();
    // The engine has no AP map yet (waploc, issue 5): every estimate is null.
    for (const auto& ap : in.aps) {
        out.push_back({{"bssid", ap.bssid}, {"true_enu_m", {ap.enu_m.x(), ap.enu_m.y(), ap.enu_m.z()}},
                       {"est_enu_m", nullptr}, {"error_m", nullptr}});
    }
    return out;
}

std::int64_t first_truth_ns(const Inputs& in) {
    std::int64_t t0 = in.truth.begin()->second.first_ns();
    for (const auto& [id, t] : in.truth) t0 = std::min(t0, t.first_ns());
    return t0;
}

json series_json(const Inputs& in, const std::vector<ScoredFix>& fixes, const json& aps) {
    const std::int64_t t0 = first_truth_ns(in);
    auto secs = [t0](std::int64_t t) { return static_cast<double>(t - t0) * 1e-9; };
    json devices = json::array();
    std::set<std::string> ids;
    for (const auto& d : in.manifest.devices) ids.insert(d.id);
    for (const auto& [id, t] : in.truth) ids.insert(id);
    for (const auto& id : ids) {
        json d = {{"id", id}, {"truth", json::array()}, {"fixes", json::array()}};
        if (auto it = in.truth.find(id); it != in.truth.end()) {
            for (const auto& r : it->second.rows()) {
                d["truth"].push_back({secs(hal::to_ns(r.row.t)), r.row.east_m, r.row.north_m, r.zone});
            }
        }
        for (const auto& f : fixes) {
            if (f.device == id) d["fixes"].push_back({secs(f.t_ns), f.east_m, f.north_m, f.source, f.error_m, f.eph_m});
        }
        devices.push_back(std::move(d));
    }
    json series_aps = json::array();
    for (const auto& ap : aps) {
        series_aps.push_back({{"bssid", ap["bssid"]}, {"true_enu_m", ap["true_enu_m"]}, {"est_enu_m", ap["est_enu_m"]}});
    }
    return {{"devices", devices}, {"aps", series_aps}};
}

double device_seconds(const Inputs& in, const ReplayRun& run) {
    double s = 0.0;
    for (const auto& d : run.devices) {
        if (auto it = in.truth.find(d.id); it != in.truth.end()) {
            s += static_cast<double>(it->second.last_ns() - it->second.first_ns()) * 1e-9;
        } else if (d.first_mono_ns) {
            s += static_cast<double>(*d.last_mono_ns - *d.first_mono_ns) * 1e-9;
        }
    }
    return s;
}

}  // namespace

json evaluate_recording(const fs::path& dir, const EvalOptions& options) {
    const auto wall0 = std::chrono::steady_clock::now();
    const Inputs in = read_inputs(dir);
    const ReplayRun run = replay_recording(dir, in.manifest);
    ScoreCounts counts;
    const auto fixes = score_fixes(run, in.truth, in.noise, options.modules, counts);
    const auto epochs = epoch_grid(in.truth, in.period_ns);

    json out;
    out["scenario"] = scenario_json(in, dir);
    groups(fixes, epochs, in, options, out);
    out["aps"] = aps_json(in);
    out["thesis"] = in.scenario ? thesis_rows(in.scenario->thesis, out) : json::array();
    if (options.series) out["series"] = series_json(in, fixes, out["aps"]);
    const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
    const double dev_s = device_seconds(in, run);
    // The only key that differs between two runs of the same recording.
    out["run"] = {{"devices", run.devices.size()}, {"device_seconds", dev_s}, {"wall_s", wall_s},
                  {"device_seconds_per_s", wall_s > 0.0 ? json(dev_s / wall_s) : json(nullptr)},
                  {"measurements", run.measurements}, {"peer_published", run.peer_published},
                  {"peer_delivered", run.peer_delivered}, {"fixes_scored", counts.scored},
                  {"fixes_outside_truth", counts.outside_truth}, {"fixes_undated", counts.undated},
                  {"fixes_filtered", counts.filtered}};
    return out;
}

}  // namespace seampos::eval
