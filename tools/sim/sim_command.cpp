#include "tools/sim/sim_command.hpp"

namespace seampos::tools {

Subcommand add_sim_command(CLI::App& app) {
    Subcommand s;
    s.app = app.add_subcommand("sim", "(not yet built)");
    s.run = [] { return 2; };
    return s;
}

}  // namespace seampos::tools
