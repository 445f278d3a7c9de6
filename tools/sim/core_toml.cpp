#include "tools/sim/core_toml.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace seampos::sim {

namespace {
std::string fmt(double v) {
    std::ostringstream s;
    s << v;
    return s.str();
}
}  // namespace

TomlReader::TomlReader(const toml::table& table, std::string where, std::string path)
    : table_(table), where_(std::move(where)), path_(std::move(path)) {}

void TomlReader::fail(std::string_view key, const std::string& why) const {
    throw ScenarioError(where_ + ": " + dotted(key) + ": " + why);
}

std::string TomlReader::dotted(std::string_view key) const {
    if (path_.empty()) return std::string(key);
    if (key.empty()) return path_;
    return path_ + "." + std::string(key);
}

const toml::node* TomlReader::take(std::string_view key) {
    const toml::node* n = table_.get(key);
    if (n != nullptr) used_.emplace_back(key);
    return n;
}

bool TomlReader::str(std::string_view key, std::string& out) {
    const auto* n = take(key);
    if (n == nullptr) return false;
    if (!n->is_string()) fail(key, "expected a string");
    out = n->as_string()->get();
    return true;
}

bool TomlReader::boolean(std::string_view key, bool& out) {
    const auto* n = take(key);
    if (n == nullptr) return false;
    if (!n->is_boolean()) fail(key, "expected true or false");
    out = n->as_boolean()->get();
    return true;
}

bool TomlReader::number(std::string_view key, double& out, double min, double max) {
    const auto* n = take(key);
    if (n == nullptr) return false;
    if (!n->is_number()) fail(key, "expected a number");
    const double v = n->value<double>().value_or(0.0);
    if (!std::isfinite(v) || v < min || v > max) {
        fail(key, "out of range [" + fmt(min) + ", " + fmt(max) + "]");
    }
    out = v;
    return true;
}

bool TomlReader::integer(std::string_view key, std::int64_t& out, std::int64_t min, std::int64_t max) {
    const auto* n = take(key);
    if (n == nullptr) return false;
    if (!n->is_integer()) fail(key, "expected an integer");
    const std::int64_t v = n->as_integer()->get();
    if (v < min || v > max) {
        fail(key, "out of range [" + std::to_string(min) + ", " + std::to_string(max) + "]");
    }
    out = v;
    return true;
}

bool TomlReader::integer(std::string_view key, int& out, int min, int max) {
    std::int64_t v = 0;
    if (!integer(key, v, min, max)) return false;
    out = static_cast<int>(v);
    return true;
}

bool TomlReader::numbers(std::string_view key, std::vector<double>& out) {
    const auto* n = take(key);
    if (n == nullptr) return false;
    const auto* arr = n->as_array();
    if (arr == nullptr) fail(key, "expected an array of numbers");
    out.clear();
    for (const auto& e : *arr) {
        const auto v = e.value<double>();
        if (!e.is_number() || !v || !std::isfinite(*v)) fail(key, "expected an array of numbers");
        out.push_back(*v);
    }
    return true;
}

bool TomlReader::strings(std::string_view key, std::vector<std::string>& out) {
    const auto* n = take(key);
    if (n == nullptr) return false;
    const auto* arr = n->as_array();
    if (arr == nullptr) fail(key, "expected an array of strings");
    out.clear();
    for (const auto& e : *arr) {
        if (!e.is_string()) fail(key, "expected an array of strings");
        out.push_back(e.as_string()->get());
    }
    return true;
}

bool TomlReader::vec2(std::string_view key, Eigen::Vector2d& out) {
    std::vector<double> v;
    if (!numbers(key, v)) return false;
    if (v.size() != 2) fail(key, "expected [east_m, north_m]");
    out = {v[0], v[1]};
    return true;
}

bool TomlReader::vec3(std::string_view key, Eigen::Vector3d& out) {
    std::vector<double> v;
    if (!numbers(key, v)) return false;
    if (v.size() != 3) fail(key, "expected [east_m, north_m, up_m]");
    out = {v[0], v[1], v[2]};
    return true;
}

bool TomlReader::points(std::string_view key, std::vector<Eigen::Vector2d>& out) {
    const auto* n = take(key);
    if (n == nullptr) return false;
    const auto* arr = n->as_array();
    if (arr == nullptr) fail(key, "expected an array of [east_m, north_m] points");
    out.clear();
    for (const auto& p : *arr) {
        const auto* pa = p.as_array();
        if (pa == nullptr || pa->size() != 2 || !(*pa)[0].is_number() || !(*pa)[1].is_number()) {
            fail(key, "expected an array of [east_m, north_m] points");
        }
        out.emplace_back((*pa)[0].value<double>().value_or(0.0), (*pa)[1].value<double>().value_or(0.0));
    }
    return true;
}

const toml::table* TomlReader::table(std::string_view key) {
    const auto* n = take(key);
    if (n == nullptr) return nullptr;
    if (!n->is_table()) fail(key, "expected a table");
    return n->as_table();
}

std::vector<const toml::table*> TomlReader::tables(std::string_view key) {
    std::vector<const toml::table*> out;
    const auto* n = take(key);
    if (n == nullptr) return out;
    const auto* arr = n->as_array();
    if (arr == nullptr) fail(key, "expected an array of tables ([[" + std::string(key) + "]])");
    for (const auto& e : *arr) {
        if (!e.is_table()) fail(key, "expected an array of tables ([[" + std::string(key) + "]])");
        out.push_back(e.as_table());
    }
    return out;
}

void TomlReader::finish() const {
    for (auto&& [k, v] : table_) {
        if (std::find(used_.begin(), used_.end(), k.str()) == used_.end()) fail(k.str(), "unknown key");
    }
}

}  // namespace seampos::sim
