#include "bt_tools.hpp"

#include <array>
#include <cstdio>
#include <sys/wait.h>

namespace seampos::sim::test {

std::optional<std::string> run_capture(const std::string& command) {
    FILE* pipe = popen(command.c_str(), "r");
    if (pipe == nullptr) return std::nullopt;
    std::string out;
    std::array<char, 4096> buf{};
    std::size_t n = 0;
    while ((n = std::fread(buf.data(), 1, buf.size(), pipe)) > 0) out.append(buf.data(), n);
    const int status = pclose(pipe);
    if (status == -1 || !WIFEXITED(status) || WEXITSTATUS(status) != 0) return std::nullopt;
    return out;
}

bool have_tool(const std::string& tool) {
    return run_capture("command -v " + tool + " >/dev/null 2>&1 && echo yes").value_or("") == "yes\n";
}

}  // namespace seampos::sim::test
