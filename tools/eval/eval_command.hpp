// `seampos eval` (docs/cli.md).
#pragma once

#include "tools/command.hpp"

namespace seampos::tools {

Subcommand add_eval_command(CLI::App& app);

}  // namespace seampos::tools
