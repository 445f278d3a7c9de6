// `seampos plot` (docs/cli.md).
#pragma once

#include "tools/command.hpp"

namespace seampos::tools {

Subcommand add_plot_command(CLI::App& app);

}  // namespace seampos::tools
