// seampos eval: replays a recording through one engine per device (peers linked
// in process) and scores every fix against truth.csv, beside the Cramér-Rao
// bound for the same epochs. docs/eval.md documents every figure.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace seampos::eval {

struct EvalOptions {
    std::vector<std::string> modules;  // empty: every module the engine ran
    bool series = false;               // add the per-epoch "series" object (for plotting)
    // Table 4-1 test preset (1-4, engine::waploc_thesis_test) for the main run;
    // empty: the engine's default WiFi config.
    std::optional<int> wifi_test;
    bool known_aps = false;            // load aps.csv into every engine (also: "known AP" rows)
    // The main run's reference positions per AP locator (3-32; empty: its
    // config's). The Table 4-1 test runs keep their own (3 or 7).
    std::optional<std::size_t> max_references;
    // The engines' configuration file (seamposd's format); empty: the shipped
    // config/seampos.toml. Nothing else configures them (eval_config.hpp).
    std::optional<std::filesystem::path> config_file;
    // The matched-model study: the scenario's generating parameters written
    // over the file's. Reported as such ("engine_config.source" = "oracle").
    bool oracle_config = false;
};

// The evaluation as one JSON object. Keys (docs/eval.md): scenario, overall,
// by_module, by_zone, by_device (each {rmse_m, mean_m, std_m, cep50_m, cep95_m,
// availability, ttff_s, crlb_rmse_m, crlb_ratio, nees, epochs}); by_module is
// scored from every module's own fixes, the rest from the published ones;
// wifi_config, ap_overall, ap_estimates_overall (every solved estimate, located
// or not), aps (per AP), wifi_tests ({"N": {config, ap_overall,
// ap_estimates_overall, aps}} for the Table 4-1 tests the thesis rows name),
// thesis, run, and with
// options.series:
//   "series": {
//     "devices": [{"id": "p0",
//                  "truth": [[t_s, east_m, north_m, zone], ...],
//                  "fixes": [[t_s, east_m, north_m, source, error_m, eph_m], ...]}],
//     "aps": [{"bssid": "...", "true_enu_m": [e, n, u], "est_enu_m": [e, n, u] or null}]
//   }
// t_s is seconds since the recording's first truth row. Throws std::runtime_error
// (RecordingError and others) with a message naming the file on bad input.
nlohmann::json evaluate_recording(const std::filesystem::path& dir, const EvalOptions& options);

// The human-readable report of an evaluation (tables, the thesis's rows beside ours).
std::string format_report(const nlohmann::json& evaluation);

}  // namespace seampos::eval
