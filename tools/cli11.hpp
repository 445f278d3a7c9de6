// CLI11 with one GCC false positive silenced: -Wnull-dereference fires inside its
// inlined string functions (CLI/StringTools.hpp), not in seampos code.
#pragma once

#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wnull-dereference"
#endif
#include <CLI/CLI.hpp>
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic pop
#endif
