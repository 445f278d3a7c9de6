// evaluate_recording: replay, score, group, and assemble the JSON of eval.hpp.
#include "tools/eval/eval.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <set>

#include "tools/eval/eval_aps.hpp"
#include "tools/eval/eval_config.hpp"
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
    std::shared_ptr<const sim::Scenario> scenario;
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
        in.scenario = std::make_shared<const sim::Scenario>(sim::load_scenario(copy));
        if (in.scenario->gnss.rate_hz > 0.0) {
            in.period_ns = std::llround(1e9 / in.scenario->gnss.rate_hz);
        }
        in.noise.world = std::make_shared<const sim::World>(*in.scenario, in.scenario->seed);
        in.noise.error_model = in.scenario->error_model;
        in.noise.scenario = in.scenario;
    }
    for (const auto& ap : in.aps) in.noise.ap_truth[upper(ap.bssid)] = ap.enu_m;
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

json groups(const std::vector<ScoredFix>& fixes, const std::vector<ScoredFix>& module_fixes,
            const std::vector<GridEpoch>& epochs, const Inputs& in, const EvalOptions& options, json& out) {
    const auto all = [](const auto&) { return true; };
    out["overall"] = group(fixes, epochs, in.period_ns, all, all);
    std::set<std::string> modules(options.modules.begin(), options.modules.end());
    std::set<std::string> zones;
    std::set<std::string> devices;
    for (const auto& f : fixes) zones.insert(f.zone);
    for (const auto& f : module_fixes) modules.insert(f.source);
    for (const auto& e : epochs) { zones.insert(e.zone); devices.insert(e.device); }
    for (const auto& d : in.manifest.devices) devices.insert(d.id);
    for (const auto& m : modules) {
        out["by_module"][m] = group(module_fixes, epochs, in.period_ns, [&](const ScoredFix& f) { return f.source == m; }, all);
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

// The Table 4-1 tests the scenario's thesis rows ask for ("test N" in a label).
std::set<int> thesis_tests(const Inputs& in) {
    std::set<int> out;
    if (!in.scenario) return out;
    for (const auto& r : in.scenario->thesis) {
        if (auto n = thesis_test_of(r.label)) out.insert(*n);
    }
    return out;
}

// Thesis §3.5.2 positions the phone from APs whose positions are known: rows
// labelled "known AP(s)" (or --known-aps) load aps.csv into every engine.
bool wants_known_aps(const Inputs& in, const EvalOptions& options) {
    if (options.known_aps) return true;
    if (!in.scenario) return false;
    for (const auto& r : in.scenario->thesis) {
        if (upper(r.label).find("KNOWN AP") != std::string::npos) return true;
    }
    return false;
}

// One run's engines: the evaluation's configuration (a config file, or the
// oracle study), with the Table 4-1 test's protocol (reference policy and
// count, resync) written over it when the run is one of those tests.
ReplayOptions replay_options(const Inputs& in, const EvalOptions& options, const EvalEngineConfig& config,
                             std::optional<int> test) {
    ReplayOptions r;
    r.engine = config.engine;
    if (test) r.engine.wifi = engine::waploc_thesis_test(*test, r.engine.wifi);
    r.ap_truth = in.noise.ap_truth;
    if (wants_known_aps(in, options) && in.manifest.origin) r.known_aps = in.aps;
    return r;
}

json wifi_config_json(const ReplayOptions& r, std::optional<int> test) {
    const auto& w = r.engine.wifi;
    const auto& l = w.locator;
    return {{"test", test ? json(*test) : json(nullptr)},
            {"policy", l.policy == engine::ReferencePolicy::KeepFirst ? "keep-first" : "replace-by-hdop"},
            {"max_references", l.max_references}, {"clock_window_s", l.clock_window_s},
            {"resync_interval_s", w.sync.resync_interval_s}, {"known_aps", r.known_aps.size()},
            {"fix_error_correlation_s", l.fix_error_correlation_s},
            {"synced_ap_sigma_ns", w.synced_aps.offset_sigma_ns},
            {"synced_ap_correlation_s", w.synced_aps.correlation_s},
            {"synced_ap_shared_reference", w.synced_aps.shared_reference},
            {"synced_ap_reference_sigma_ns", w.synced_aps.reference_sigma_ns},
            {"synced_ap_copy_interval_s", w.synced_aps.copy_interval_s}};
}

std::vector<ApSample> all_samples(const ReplayRun& run, std::vector<ApSample> DeviceRun::*which) {
    std::vector<ApSample> out;
    for (const auto& d : run.devices) out.insert(out.end(), (d.*which).begin(), (d.*which).end());
    return out;
}

// The AP figures of one run: {"config", "ap_overall", "aps": [per AP],
// "ap_estimates_overall" (every solved estimate, located or not)}.
json ap_json(const Inputs& in, const ReplayRun& run, const ReplayOptions& r, std::optional<int> test) {
    const ApMetrics m = ap_metrics(all_samples(run, &DeviceRun::ap_samples), in.aps, first_truth_ns(in));
    const ApMetrics e = ap_metrics(all_samples(run, &DeviceRun::ap_estimate_samples), in.aps, first_truth_ns(in));
    json rows = json::array();
    for (const auto& row : m.rows) rows.push_back(to_json(row));
    return {{"config", wifi_config_json(r, test)}, {"ap_overall", to_json(m.overall)}, {"aps", rows},
            {"ap_estimates_overall", to_json(e.overall)}, {"ap_final", to_json(ap_final(e))}};
}

// One replay per Table 4-1 test the rows name (the primary run when it is that
// test with nothing overridden).
json wifi_tests_json(const fs::path& dir, const Inputs& in, const EvalOptions& options,
                     const EvalEngineConfig& config, const json& primary_aps) {
    json out = json::object();
    for (int n : thesis_tests(in)) {
        if (options.wifi_test == n && !options.max_references) {
            out[std::to_string(n)] = primary_aps;
            continue;
        }
        const auto r = replay_options(in, options, config, n);
        out[std::to_string(n)] = ap_json(in, replay_recording(dir, in.manifest, r), r, n);
    }
    return out;
}

json run_json(const Inputs& in, const ReplayRun& run, const ScoreCounts& counts, double wall_s) {
    const double dev_s = device_seconds(in, run);
    std::size_t module_fixes = 0, samples = 0;
    for (const auto& d : run.devices) { module_fixes += d.module_fixes.size(); samples += d.ap_samples.size(); }
    return {{"devices", run.devices.size()}, {"device_seconds", dev_s}, {"wall_s", wall_s},
            {"device_seconds_per_s", wall_s > 0.0 ? json(dev_s / wall_s) : json(nullptr)},
            {"measurements", run.measurements}, {"peer_published", run.peer_published},
            {"peer_delivered", run.peer_delivered}, {"fixes_scored", counts.scored},
            {"fixes_outside_truth", counts.outside_truth}, {"fixes_undated", counts.undated},
            {"fixes_filtered", counts.filtered}, {"module_fixes", module_fixes}, {"ap_samples", samples}};
}

// The file's configuration, or with --oracle-config the scenario's generating
// parameters written over it (a recording without scenario.toml has none).
EvalEngineConfig engine_config(const Inputs& in, const EvalOptions& options) {
    EvalEngineConfig config = load_eval_config(options.config_file);
    if (!options.oracle_config) return config;
    if (!in.scenario) throw std::runtime_error("--oracle-config: the recording has no scenario.toml to take the model from");
    return oracle_config(std::move(config), *in.scenario);
}

}  // namespace

json evaluate_recording(const fs::path& dir, const EvalOptions& options) {
    const auto wall0 = std::chrono::steady_clock::now();
    const Inputs in = read_inputs(dir);
    const EvalEngineConfig config = engine_config(in, options);
    ReplayOptions primary = replay_options(in, options, config, options.wifi_test);
    if (options.max_references) primary.engine.wifi.locator.max_references = *options.max_references;
    const ReplayRun run = replay_recording(dir, in.manifest, primary);
    NoiseModel noise = in.noise;
    noise.wifi_device_bias = primary.engine.wifi.position.estimate_device_bias;
    ScoreCounts counts, module_counts;
    const auto fixes = score_fixes(run, in.truth, noise, options.modules, counts);
    const auto module_fixes = score_fixes(run, in.truth, noise, options.modules, module_counts, FixSet::Modules);
    const auto epochs = epoch_grid(in.truth, in.period_ns);

    json out;
    out["scenario"] = scenario_json(in, dir);
    out["engine_config"] = {{"source", config.source}, {"file", config.file}, {"warnings", config.warnings}};
    groups(fixes, module_fixes, epochs, in, options, out);
    const json primary_aps = ap_json(in, run, primary, options.wifi_test);
    out["wifi_config"] = primary_aps["config"];
    out["ap_overall"] = primary_aps["ap_overall"];
    out["ap_estimates_overall"] = primary_aps["ap_estimates_overall"];
    out["ap_final"] = primary_aps["ap_final"];
    out["aps"] = primary_aps["aps"];
    out["wifi_tests"] = wifi_tests_json(dir, in, options, config, primary_aps);
    out["thesis"] = in.scenario ? thesis_rows(in.scenario->thesis, out) : json::array();
    if (options.series) out["series"] = series_json(in, fixes, out["aps"]);
    const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
    // The only key that differs between two runs of the same recording.
    out["run"] = run_json(in, run, counts, wall_s);
    return out;
}

}  // namespace seampos::eval
