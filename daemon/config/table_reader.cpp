// TableReader: the strict walk over one TOML table that every table's reader uses.
#include "daemon/config/table_reader.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace seampos::daemon::config_detail {
namespace {

std::string fmt(double v) {
    std::ostringstream s;
    s << v;
    return s.str();
}

}  // namespace

std::uint32_t line_of(const toml::node& n) { return static_cast<std::uint32_t>(n.source().begin.line); }

void TableReader::fail(const toml::node& n, std::string_view key, const std::string& why) const {
    throw ConfigError(context_.file, line_of(n), dotted(key), why);
}

std::string TableReader::dotted(std::string_view key) const {
    return path_.empty() ? std::string(key) : path_ + "." + std::string(key);
}

// TOML itself refuses a key written twice; a key and its old name are two
// keys to TOML, so the same setting written both ways is caught here.
void TableReader::mark_written(const std::string& dotted_key, const toml::node& n, std::string_view as) {
    const auto [it, inserted] = context_.written.emplace(dotted_key, line_of(n));
    if (!inserted) {
        fail(n, as, "sets '" + dotted_key + "', which line " + std::to_string(it->second) +
                        " sets already (under its old or new name); keep one");
    }
}

const toml::node* TableReader::take(std::string_view key) {
    const toml::node* n = table_.get(key);
    if (n == nullptr) return nullptr;
    used_.emplace_back(key);
    if (!n->is_table()) mark_written(dotted(key), *n, key);
    return n;
}

const toml::node* TableReader::renamed(std::string_view old_key, std::initializer_list<std::string_view> new_keys) {
    const toml::node* n = table_.get(old_key);
    if (n == nullptr) return nullptr;
    used_.emplace_back(old_key);
    ConfigWarning w{context_.file, line_of(*n), dotted(old_key), {}};
    for (const std::string_view k : new_keys) {
        mark_written(std::string(k), *n, old_key);
        w.new_keys.emplace_back(k);
    }
    if (context_.warnings != nullptr) context_.warnings->push_back(std::move(w));
    return n;
}

std::optional<TableReader> TableReader::subtable(std::string_view key) {
    const auto* n = take(key);
    if (n == nullptr) return std::nullopt;
    if (!n->is_table()) fail(*n, key, "expected a table");
    return TableReader(*n->as_table(), dotted(key), context_);
}

void TableReader::str(std::string_view key, std::string& out) {
    if (const auto* n = take(key)) {
        if (!n->is_string()) fail(*n, key, "expected a string");
        out = n->as_string()->get();
    }
}

void TableReader::boolean(std::string_view key, bool& out) {
    if (const auto* n = take(key)) boolean_value(*n, key, out);
}

void TableReader::number(std::string_view key, double& out, double min, double max) {
    if (const auto* n = take(key)) number_value(*n, key, out, min, max);
}

void TableReader::boolean_value(const toml::node& n, std::string_view key, bool& out) const {
    if (!n.is_boolean()) fail(n, key, "expected true or false");
    out = n.as_boolean()->get();
}

void TableReader::number_value(const toml::node& n, std::string_view key, double& out, double min,
                               double max) const {
    if (!n.is_number()) fail(n, key, "expected a number");
    const double v = n.value<double>().value_or(0.0);
    if (!std::isfinite(v) || v < min || v > max) fail(n, key, "out of range [" + fmt(min) + ", " + fmt(max) + "]");
    out = v;
}

std::int64_t TableReader::integer_value(const toml::node& n, std::string_view key, std::int64_t min,
                                        std::int64_t max) const {
    if (!n.is_integer()) fail(n, key, "expected an integer");
    const std::int64_t v = n.as_integer()->get();
    if (v < min || v > max) fail(n, key, "out of range [" + std::to_string(min) + ", " + std::to_string(max) + "]");
    return v;
}

std::size_t TableReader::choice_value(const toml::node& n, std::string_view key,
                                      const std::vector<std::string_view>& names) const {
    const std::string v = n.is_string() ? n.as_string()->get() : std::string();
    for (std::size_t i = 0; i < names.size(); ++i) {
        if (names[i] == v) return i;
    }
    std::string list;
    for (const auto& name : names) list += (list.empty() ? "\"" : ", \"") + std::string(name) + "\"";
    fail(n, key, "expected one of " + list);
}

void TableReader::finish() const {
    for (auto&& [k, v] : table_) {
        if (std::find(used_.begin(), used_.end(), k.str()) == used_.end()) fail(v, k.str(), "unknown key");
    }
}

}  // namespace seampos::daemon::config_detail
