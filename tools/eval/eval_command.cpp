#include "tools/eval/eval_command.hpp"

#include <iostream>
#include <memory>
#include <sstream>

#include "engine/wifi/waploc.hpp"
#include "tools/eval/eval.hpp"

namespace seampos::tools {

namespace {

struct EvalArgs {
    std::string dir;
    bool json = false;
    std::string modules;  // comma-separated
    bool series = false;
    int wifi_test = 0;  // 0: the engine's default WiFi config
    bool known_aps = false;
    std::size_t max_references = 0;  // 0: the config's
    std::string config;  // empty: the shipped config/seampos.toml
    bool oracle_config = false;
};

std::vector<std::string> split_modules(const std::string& list) {
    std::vector<std::string> out;
    std::stringstream ss(list);
    std::string m;
    while (std::getline(ss, m, ',')) {
        if (!m.empty()) out.push_back(m);
    }
    return out;
}

int run_eval(const EvalArgs& args) {
    eval::EvalOptions options;
    options.modules = split_modules(args.modules);
    options.series = args.series;
    if (args.wifi_test != 0) options.wifi_test = args.wifi_test;
    options.known_aps = args.known_aps;
    if (args.max_references != 0) options.max_references = args.max_references;
    if (!args.config.empty()) options.config_file = args.config;
    options.oracle_config = args.oracle_config;
    const auto evaluation = eval::evaluate_recording(args.dir, options);
    // On stderr, so --json's stdout stays one JSON object.
    for (const auto& w : evaluation["engine_config"]["warnings"]) std::cerr << w.get<std::string>() << "\n";
    if (args.json) {
        std::cout << evaluation.dump(2) << "\n";
    } else {
        std::cout << eval::format_report(evaluation);
    }
    return 0;
}

}  // namespace

Subcommand add_eval_command(CLI::App& app) {
    auto args = std::make_shared<EvalArgs>();
    Subcommand s;
    s.app = app.add_subcommand("eval", "replay a recording through the engine and score it against truth");
    s.app->add_option("DIR", args->dir, "recording folder (with truth.csv)")->required();
    s.app->add_flag("--json", args->json, "print the evaluation as one JSON object (docs/eval.md)");
    s.app->add_option("--modules", args->modules,
                      "score only these sources, comma-separated (gnss,wifi,sils,sils+ap,unils)");
    s.app->add_flag("--series", args->series, "add the per-epoch \"series\" object (for seampos plot)");
    s.app->add_option("--wifi-test", args->wifi_test,
                      "run the engine with the thesis Table 4-1 test N preset (1-4) instead of its default")
        ->check(CLI::Range(1, 4));
    s.app->add_flag("--known-aps", args->known_aps,
                    "give every engine the true AP positions of aps.csv (thesis 3.5.2's known APs)");
    s.app->add_option("--max-references", args->max_references,
                      "reference positions per AP locator in the main run (3-32; the Table 4-1 test runs keep theirs)")
        ->check(CLI::Range(3, static_cast<int>(engine::kMaxApReferences)));
    s.app->add_option("--config", args->config,
                      "configure the engines from this seamposd config file (default: the shipped config/seampos.toml)")
        ->check(CLI::ExistingFile);
    s.app->add_flag("--oracle-config", args->oracle_config,
                    "matched-model study: write the scenario's generating parameters into the engines' config "
                    "(never the headline; docs/eval.md)");
    s.run = [args] { return run_eval(*args); };
    return s;
}

}  // namespace seampos::tools
