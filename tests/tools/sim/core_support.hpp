// Helpers of the core simulator tests: a scratch folder (the eval tests' temp
// folder, one implementation for both) and the bundled scenarios' folder.
#pragma once

#include <filesystem>
#include <string>

#include "tests/tools/eval/eval_support.hpp"

namespace seampos::test {

class ScratchDir : public EvalTempDir {
public:
    std::filesystem::path write(const std::string& name, const std::string& text) const {
        write_text(path() / name, text);
        return path() / name;
    }
};

inline std::filesystem::path bundled_scenarios() { return std::filesystem::path(SEAMPOS_SOURCE_DIR) / "scenarios"; }

}  // namespace seampos::test
