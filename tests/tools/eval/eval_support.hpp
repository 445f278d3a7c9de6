// Shared by the eval tests: temp folders, file helpers, the demo recording's path.
#pragma once

#include "support/temp_dir.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>

namespace seampos::test {

inline std::filesystem::path demo_dir() { return std::filesystem::path(SEAMPOS_BINARY_DIR) / "demo-recording"; }

using EvalTempDir = TempDir;

inline std::string slurp(const std::filesystem::path& p) {
    std::ifstream in(p, std::ios::binary);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
}

inline void write_text(const std::filesystem::path& p, const std::string& text) {
    std::ofstream(p, std::ios::binary) << text;
}

}  // namespace seampos::test
