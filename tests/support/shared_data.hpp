// Locates ../shared/data (CMake cache variable SEAMPOS_SHARED_DIR). When it is
// missing, a test fails under CI=true and skips with a message elsewhere.
#pragma once

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <string>
#include <string_view>

namespace seampos::test {

inline std::filesystem::path shared_dir() { return SEAMPOS_SHARED_DIR; }

inline bool running_in_ci() {
    const char* ci = std::getenv("CI");
    return ci != nullptr && std::string_view(ci) == "true";
}

}  // namespace seampos::test

// Use at the top of a test body: binds `var` to shared_dir()/relative or skips/fails.
#define SEAMPOS_REQUIRE_SHARED(var, relative)                                              \
    const std::filesystem::path var = ::seampos::test::shared_dir() / (relative);          \
    if (!std::filesystem::exists(var)) {                                                   \
        if (::seampos::test::running_in_ci()) {                                            \
            FAIL() << "shared test data missing under CI: " << var                         \
                   << " (set -DSEAMPOS_SHARED_DIR=...)";                                   \
        }                                                                                  \
        GTEST_SKIP() << "shared test data not found at " << var                            \
                     << "; set -DSEAMPOS_SHARED_DIR to the shared/ folder to run this test"; \
    }
