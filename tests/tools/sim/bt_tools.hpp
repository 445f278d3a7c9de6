// Runs the Debian decoders (btmon, tshark) on a btsnoop file for the bt tests.
#pragma once

#include <optional>
#include <string>

namespace seampos::sim::test {

// The command's stdout, or nullopt when it could not run or exited non-zero.
std::optional<std::string> run_capture(const std::string& command);
// true when `tool` is on PATH.
bool have_tool(const std::string& tool);

}  // namespace seampos::sim::test
