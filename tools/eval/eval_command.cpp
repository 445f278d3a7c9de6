#include "tools/eval/eval_command.hpp"

namespace seampos::tools {

Subcommand add_eval_command(CLI::App& app) {
    Subcommand s;
    s.app = app.add_subcommand("eval", "(not yet built)");
    s.run = [] { return 2; };
    return s;
}

}  // namespace seampos::tools
