#include "tools/plot/plot_command.hpp"

namespace seampos::tools {

Subcommand add_plot_command(CLI::App& app) {
    Subcommand s;
    s.app = app.add_subcommand("plot", "(not yet built)");
    s.run = [] { return 2; };
    return s;
}

}  // namespace seampos::tools
