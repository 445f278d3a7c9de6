// One `seampos` subcommand defined outside main.cpp: it registers its options on
// the app and returns what to run when the user chose it.
#pragma once

#include <functional>

#include "tools/cli11.hpp"

namespace seampos::tools {

struct Subcommand {
    CLI::App* app = nullptr;
    std::function<int()> run;  // exit status; may throw std::exception (printed by main)
};

}  // namespace seampos::tools
