// Where eval's engines get their configuration: a seamposd configuration file,
// read by the daemon's own parser, and nothing else. The default is the file
// seampos ships (config/seampos.toml); `seampos eval --config FILE` reads
// another. The recording's scenario.toml, its truth and the simulator's
// constants never reach the engine, so an estimate cannot lean on knowledge a
// deployed daemon would not have (docs/eval.md "Configured as deployed").
//
// The one exception is a named study: --oracle-config writes the scenario's
// generating parameters into the engine (a matched-model run). Its JSON says
// so ("engine_config": {"source": "oracle", ...}) and reports keep it apart.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "engine/engine.hpp"

namespace seampos::sim {
struct Scenario;
}

namespace seampos::eval {

struct EvalEngineConfig {
    engine::EngineConfig engine;
    std::string source;                  // "shipped", "file", or "oracle"
    std::string file;                    // the file read ("config/seampos.toml" when shipped)
    std::vector<std::string> warnings;   // old key names the file used (the daemon logs the same)
};

// Reads `file`, or the shipped configuration when empty. Throws
// daemon::ConfigError (file, line, key) on a bad file, as seamposd does.
EvalEngineConfig load_eval_config(const std::optional<std::filesystem::path>& file);

// The matched-model study: `base` with the scenario's generating parameters
// written in (which APs are synced to UTC and how well, the GNSS error's
// correlation time). Never the headline (docs/eval.md).
EvalEngineConfig oracle_config(EvalEngineConfig base, const sim::Scenario& scenario);

}  // namespace seampos::eval
