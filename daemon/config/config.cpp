// TOML config loader: the top of the file and the checks across tables. Each
// table has its own reader (daemon_tables.cpp, sources.cpp, engine_*.cpp);
// table_reader.hpp says how strict they are.
#include "daemon/config/config.hpp"

#include <toml++/toml.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <fstream>
#include <sstream>

#include "daemon/config/table_reader.hpp"

namespace seampos::daemon {
namespace {

using config_detail::ReadContext;
using config_detail::TableReader;

std::string message(const std::string& file, std::uint32_t line, const std::string& key,
                    const std::string& why) {
    // Appended piece by piece: GCC 12 at -O3 reports a false -Wrestrict on
    // `"literal" + std::string` (GCC bug 105651).
    std::string m = file.empty() ? std::string("config") : file;
    if (line > 0) m.append(":").append(std::to_string(line));
    if (!key.empty()) m.append(": key '").append(key).append("'");
    return m.append(": ").append(why);
}

// The engine's own rules over its settings, named by the key that holds the
// field (the keys are the field names) and its line when it was written.
void check_engine(const engine::EngineConfig& e, const ReadContext& context) {
    const auto problem = e.validate();
    if (!problem) return;
    const std::string key = "engine." + problem->field;
    const auto it = context.written.find(key);
    throw ConfigError(context.file, it != context.written.end() ? it->second : 0, key, problem->why);
}

}  // namespace

ConfigError::ConfigError(std::string file_, std::uint32_t line_, std::string key_,
                         const std::string& why)
    : std::runtime_error(message(file_, line_, key_, why)),
      file(std::move(file_)),
      line(line_),
      key(std::move(key_)) {}

std::string ConfigWarning::message() const {
    std::string now;
    for (const auto& k : new_keys) now += (now.empty() ? "'" : " and '") + k + "'";
    return daemon::message(file, line, key,
                           "renamed: write " + now + " instead (the old name is read for this release only)");
}

bool is_log_level(std::string_view level) {
    constexpr std::array<std::string_view, 7> kLevels{"trace", "debug", "info", "warn",
                                                      "error", "critical", "off"};
    return std::find(kLevels.begin(), kLevels.end(), level) != kLevels.end();
}

Config parse_config(std::string_view text, const std::string& file) {
    toml::table root;
    try {
        root = toml::parse(text, file);
    } catch (const toml::parse_error& e) {
        throw ConfigError(file, static_cast<std::uint32_t>(e.source().begin.line), "",
                          std::string(e.description()));
    }
    Config c;
    c.file = file;
    ReadContext context{file, &c.warnings, {}};
    TableReader top(root, "", context);
    if (auto t = top.subtable("daemon")) config_detail::read_daemon(*t, c.daemon);
    if (auto t = top.subtable("engine")) config_detail::read_engine(*t, c.engine);
    if (const auto* n = top.take("source")) config_detail::read_sources(*n, c.sources, file);
    if (auto t = top.subtable("time")) config_detail::read_legacy_time(*t, c.engine.time);
    if (auto t = top.subtable("replay")) config_detail::read_replay(*t, c.replay);
    if (auto t = top.subtable("record")) config_detail::read_record(*t, c.record);
    top.finish();
    check_engine(c.engine, context);
    return c;
}

Config load_config(const std::filesystem::path& file) {
    std::ifstream in(file, std::ios::binary);
    if (!in) throw ConfigError(file.string(), 0, "", "cannot open the config file");
    std::ostringstream text;
    text << in.rdbuf();
    return parse_config(text.str(), file.string());
}

void validate(const Config& c) {
    const std::string file = c.file.string();
    if (!is_log_level(c.daemon.log_level)) {
        throw ConfigError(file, 0, "daemon.log_level", "unknown level '" + c.daemon.log_level + "'");
    }
    if (c.daemon.socket.empty()) throw ConfigError(file, 0, "daemon.socket", "must not be empty");
    if (c.daemon.client_high_water_bytes >= c.daemon.client_queue_max_bytes) {
        throw ConfigError(file, 0, "daemon.client_high_water_bytes",
                          "must be below daemon.client_queue_max_bytes");
    }
    if (!(c.replay.rate > 0.0) || !std::isfinite(c.replay.rate)) {
        throw ConfigError(file, 0, "replay.rate", "must be a positive number");
    }
    check_device_ids(c.sources, file);
    if (c.replay.wait_client && c.replay.dir.empty()) {
        throw ConfigError(file, 0, "replay.wait_client", "needs a replay (--replay DIR)");
    }
}

}  // namespace seampos::daemon
