// `seampos sim` (docs/simulator.md, "The seampos sim command").
#include "tools/sim/sim_command.hpp"

#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>

#include "drivers/replay/recording.hpp"
#include "tools/sim/simulate.hpp"

namespace seampos::tools {

namespace {

namespace fs = std::filesystem;

struct SimArgs {
    std::string scenario;
    std::string out;
    std::optional<std::uint64_t> seed;
    std::string error_model;
    bool list = false;
    bool force = false;
};

int print_list() {
    for (const auto& s : sim::list_scenarios()) {
        std::printf("%-24s  %s  |  %s\n", s.name.c_str(), s.reproduces.c_str(), s.title.c_str());
    }
    return 0;
}

// --force replaces an earlier recording, never a folder that holds something else.
void clear_out_dir(const fs::path& out, bool force) {
    if (!fs::exists(out) || (fs::is_directory(out) && fs::is_empty(out))) return;
    if (!force) throw sim::ScenarioError(out.string() + ": not empty (--force replaces an earlier recording)");
    if (!fs::is_regular_file(out / drivers::replay::kManifestFile)) {
        throw sim::ScenarioError(out.string() + ": not empty and not a recording; refusing to delete it");
    }
    fs::remove_all(out);
}

void print_summary(const sim::SimSummary& s, const fs::path& out) {
    std::printf("%s: scenario %s, seed %llu\n", out.string().c_str(), s.scenario.c_str(),
                static_cast<unsigned long long>(s.seed));
    for (const auto& f : s.files) {
        std::printf("  %-28s %10llu records %12llu bytes\n", f.path.c_str(),
                    static_cast<unsigned long long>(f.records), static_cast<unsigned long long>(f.bytes));
    }
    const double rate = s.wall_s > 0 ? s.device_seconds / s.wall_s : 0.0;
    std::printf("  total %llu bytes; %.0f device-seconds in %.3f s (%.0f device-seconds per second)\n",
                static_cast<unsigned long long>(s.total_bytes), s.device_seconds, s.wall_s, rate);
}

int run(const SimArgs& a) {
    if (a.list) return print_list();
    if (a.scenario.empty() || a.out.empty()) throw sim::ScenarioError("seampos sim: --scenario and --out are required");
    const sim::Scenario scenario = sim::load_scenario(sim::find_scenario(a.scenario));
    sim::SimOptions options;
    options.seed = a.seed;
    options.error_model = scenario.error_model;
    if (a.error_model == "thesis") options.error_model = sim::ErrorModel::Thesis;
    if (a.error_model == "realistic") options.error_model = sim::ErrorModel::Realistic;
    options.progress = isatty(STDERR_FILENO) == 1;
    clear_out_dir(a.out, a.force);
    print_summary(sim::simulate(scenario, options, a.out), a.out);
    return 0;
}

}  // namespace

Subcommand add_sim_command(CLI::App& app) {
    auto args = std::make_shared<SimArgs>();
    Subcommand s;
    s.app = app.add_subcommand("sim", "simulate a scenario into a recording folder with ground truth");
    s.app->add_option("--scenario", args->scenario, "scenario file, or the name of a bundled one");
    s.app->add_option("--out", args->out, "recording folder to create (must be empty or absent)");
    s.app->add_option("--seed", args->seed, "random seed (default: the scenario's)");
    s.app->add_option("--error-model", args->error_model, "thesis | realistic (default: the scenario's)")
        ->check(CLI::IsMember({"thesis", "realistic"}));
    s.app->add_flag("--list", args->list, "list the bundled scenarios: name, what it reproduces, title");
    s.app->add_flag("--force", args->force, "replace an earlier recording in --out");
    s.run = [args] { return run(*args); };
    return s;
}

}  // namespace seampos::tools
