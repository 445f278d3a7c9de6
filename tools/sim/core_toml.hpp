// Strict reading of one scenario TOML table: every getter consumes a key, and
// finish() rejects any key nobody asked for, so a typo in a scenario file is an
// error naming file and key instead of a silently different experiment.
// Shared by the scenario loader and the per-source spec parsers.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include <toml++/toml.h>

#include "tools/sim/scenario.hpp"

namespace seampos::sim {

class TomlReader {
public:
    // `where` is the file (or "<text>"), `path` the dotted key prefix, e.g. "device[2]".
    TomlReader(const toml::table& table, std::string where, std::string path = {});

    // ScenarioError("<where>: <path.key>: <why>").
    [[noreturn]] void fail(std::string_view key, const std::string& why) const;
    std::string dotted(std::string_view key) const;
    const std::string& where() const { return where_; }

    const toml::node* take(std::string_view key);
    bool has(std::string_view key) const { return table_.contains(key); }
    // The node without consuming the key (to look at its type first).
    const toml::node* peek(std::string_view key) const { return table_.get(key); }

    // Each returns true when the key was present (and writes `out`).
    bool str(std::string_view key, std::string& out);
    bool boolean(std::string_view key, bool& out);
    bool number(std::string_view key, double& out, double min, double max);
    bool integer(std::string_view key, std::int64_t& out, std::int64_t min, std::int64_t max);
    bool integer(std::string_view key, int& out, int min, int max);
    bool numbers(std::string_view key, std::vector<double>& out);
    bool strings(std::string_view key, std::vector<std::string>& out);
    // [e, n] and [e, n, u]
    bool vec2(std::string_view key, Eigen::Vector2d& out);
    bool vec3(std::string_view key, Eigen::Vector3d& out);
    // [[e, n], [e, n], ...]
    bool points(std::string_view key, std::vector<Eigen::Vector2d>& out);
    const toml::table* table(std::string_view key);
    // An array of tables ([[name]]); empty when absent.
    std::vector<const toml::table*> tables(std::string_view key);

    void finish() const;

private:
    const toml::table& table_;
    std::string where_;
    std::string path_;
    std::vector<std::string> used_;
};

}  // namespace seampos::sim
