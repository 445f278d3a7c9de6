// `seampos plot DIR|EVAL.json --out FILE.svg|.png [--device ID]...`: the drawing
// itself is matplotlib's (tools/plot/seampos_plot.py, run with Debian's
// /usr/bin/python3); this side finds the evaluation, the interpreter and the
// script, and hands the evaluation over in a temporary file. docs/plot.md.
#include "tools/plot/plot_command.hpp"

#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <stdexcept>
#include <string>
#include <system_error>
#include <vector>

#include <nlohmann/json.hpp>

#include "tools/eval/eval.hpp"

extern char** environ;

namespace seampos::tools {
namespace {

namespace fs = std::filesystem;

struct PlotArgs {
    std::string input;
    std::string out;
    std::vector<std::string> devices;
};

std::string lower(std::string s) {
    std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
    return s;
}

std::string env_or(const char* name, const std::string& fallback) {
    const char* v = std::getenv(name);
    return (v != nullptr && *v != '\0') ? std::string(v) : fallback;
}

// Checked before any evaluation runs: replaying a long recording only to learn
// that the output name is unusable would waste minutes.
void check_out_extension(const std::string& out) {
    const std::string ext = lower(fs::path(out).extension().string());
    if (ext != ".svg" && ext != ".png") {
        throw std::runtime_error("--out " + out + ": the extension must be .svg or .png");
    }
}

nlohmann::json read_evaluation_file(const fs::path& file) {
    std::ifstream in(file, std::ios::binary);
    if (!in) throw std::runtime_error(file.string() + ": cannot open: " + std::strerror(errno));
    try {
        return nlohmann::json::parse(in);
    } catch (const nlohmann::json::parse_error& e) {
        throw std::runtime_error(file.string() + ": not valid JSON: " + e.what());
    }
}

// A recording folder is evaluated in process (with the per-epoch series the
// figure needs); anything else must be an evaluation JSON that has the series.
nlohmann::json load_evaluation(const std::string& input) {
    const fs::path p(input);
    std::error_code ec;
    if (!fs::exists(p, ec)) throw std::runtime_error(input + ": no such file or folder");
    if (fs::is_directory(p, ec)) {
        eval::EvalOptions options;
        options.series = true;
        return eval::evaluate_recording(p, options);
    }
    nlohmann::json doc = read_evaluation_file(p);
    if (!doc.is_object() || !doc.contains("series")) {
        throw std::runtime_error(input +
                                 ": no \"series\" in this evaluation; give the recording folder, "
                                 "or an evaluation written with its series");
    }
    return doc;
}

// The executable's own path, to tell a build tree from an installed tree.
fs::path self_exe() {
    std::error_code ec;
    fs::path p = fs::read_symlink("/proc/self/exe", ec);
    return ec ? fs::path() : p;
}

bool is_under(const fs::path& p, const fs::path& dir) {
    const auto rel = p.lexically_normal().lexically_relative(dir.lexically_normal());
    return !rel.empty() && *rel.begin() != "..";
}

// SEAMPOS_PLOT_SCRIPT; the source tree's script when running from this build
// tree (edits take effect without reinstalling); the installed copy next to the
// executable (a relocated or DESTDIR-staged prefix); the configured prefix.
fs::path find_script() {
    if (const char* env = std::getenv("SEAMPOS_PLOT_SCRIPT"); env != nullptr && *env != '\0') {
        if (!fs::is_regular_file(env)) {
            throw std::runtime_error(std::string("SEAMPOS_PLOT_SCRIPT=") + env + ": no such file");
        }
        return env;
    }
    const fs::path exe = self_exe();
    std::vector<fs::path> candidates;
    if (!exe.empty() && is_under(exe, SEAMPOS_PLOT_BUILD_DIR)) candidates.emplace_back(SEAMPOS_PLOT_SOURCE_SCRIPT);
    if (!exe.empty()) candidates.push_back(exe.parent_path() / SEAMPOS_PLOT_SCRIPT_FROM_BINDIR);
    candidates.emplace_back(SEAMPOS_PLOT_INSTALLED_SCRIPT);
    std::string looked;
    for (const auto& c : candidates) {
        std::error_code ec;
        if (fs::is_regular_file(c, ec)) return c.lexically_normal();
        looked += (looked.empty() ? "" : ", ") + c.lexically_normal().string();
    }
    throw std::runtime_error("cannot find seampos_plot.py (looked at " + looked + "); set SEAMPOS_PLOT_SCRIPT");
}

// A private temporary file that is removed however the command ends.
class TempJson {
public:
    explicit TempJson(const nlohmann::json& doc) {
        std::string tmpl = (fs::temp_directory_path() / "seampos-plot-XXXXXX.json").string();
        const int fd = ::mkstemps(tmpl.data(), 5);
        if (fd < 0) throw std::runtime_error("cannot create a temporary file in " + fs::temp_directory_path().string());
        ::close(fd);
        path_ = tmpl;
        std::ofstream out(path_, std::ios::binary | std::ios::trunc);
        out << doc.dump();
        if (!out.flush()) throw std::runtime_error(path_.string() + ": cannot write the evaluation");
    }
    ~TempJson() {
        std::error_code ec;
        fs::remove(path_, ec);
    }
    TempJson(const TempJson&) = delete;
    TempJson& operator=(const TempJson&) = delete;
    const fs::path& path() const { return path_; }

private:
    fs::path path_;
};

// Runs argv[0] without a shell (no quoting of user paths) and returns its exit status.
int run_process(const std::vector<std::string>& argv) {
    std::vector<char*> cargv;
    for (const auto& a : argv) cargv.push_back(const_cast<char*>(a.c_str()));
    cargv.push_back(nullptr);
    pid_t pid = 0;
    const int rc = ::posix_spawn(&pid, cargv[0], nullptr, nullptr, cargv.data(), environ);
    if (rc != 0) throw std::runtime_error("cannot run " + argv[0] + ": " + std::strerror(rc) + " (set SEAMPOS_PYTHON)");
    int status = 0;
    while (::waitpid(pid, &status, 0) < 0) {
        if (errno != EINTR) throw std::runtime_error(std::string("waitpid: ") + std::strerror(errno));
    }
    if (WIFEXITED(status)) return WEXITSTATUS(status);
    throw std::runtime_error(argv[0] + " ended by signal " + std::to_string(WTERMSIG(status)));
}

int run_plot(const PlotArgs& args) {
    check_out_extension(args.out);
    const fs::path script = find_script();
    const nlohmann::json evaluation = load_evaluation(args.input);
    const TempJson tmp(evaluation);
    std::vector<std::string> argv = {env_or("SEAMPOS_PYTHON", "/usr/bin/python3"), script.string(),
                                     "--input", tmp.path().string(), "--out", args.out};
    for (const auto& d : args.devices) {
        argv.insert(argv.end(), {"--device", d});
    }
    const int status = run_process(argv);
    if (status != 0) {
        // The script has printed why; its own codes (docs/plot.md) collapse to 1 here.
        std::fprintf(stderr, "seampos plot: drawing failed (%s exited with %d)\n", script.c_str(), status);
        return 1;
    }
    return 0;
}

}  // namespace

Subcommand add_plot_command(CLI::App& app) {
    auto args = std::make_shared<PlotArgs>();
    Subcommand s;
    s.app = app.add_subcommand("plot", "draw trajectories and error over time of an evaluation (SVG or PNG)");
    s.app->add_option("INPUT", args->input, "recording folder, or an evaluation JSON with series")->required();
    s.app->add_option("--out", args->out, "output file, .svg or .png")->required();
    s.app->add_option("--device", args->devices, "draw only this device (repeatable)")
        ->allow_extra_args(false);
    s.run = [args] { return run_plot(*args); };
    return s;
}

}  // namespace seampos::tools
