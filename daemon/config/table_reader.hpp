// The config loader's shared parts: TableReader walks one TOML table and is
// strict (an unknown key, a wrong type or a value out of range is a
// ConfigError naming file:line and the dotted key, because a silently ignored
// typo in a positioning daemon's config shows up much later as a wrong fix).
// Internal to daemon/config; each table's reader is in its own file.
#pragma once

#include <toml++/toml.h>

#include <array>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "daemon/config/config.hpp"

namespace seampos::daemon::config_detail {

// What every reader of one file shares: the file's name for messages, the
// deprecation warnings so far, and which key was written where, so a setting
// written under its old and its new key at once is an error, not a guess.
struct ReadContext {
    std::string file;
    std::vector<ConfigWarning>* warnings = nullptr;
    std::map<std::string, std::uint32_t> written;  // dotted key → line
};

std::uint32_t line_of(const toml::node& n);

// Walks one TOML table: each getter consumes a key; finish() rejects the rest.
// A getter's key is both the TOML key and, with the reader's path, the dotted
// name in messages. The *_value forms read a node already taken, for keys
// kept under an old name (renamed()).
class TableReader {
public:
    TableReader(const toml::table& t, std::string path, ReadContext& context)
        : table_(t), path_(std::move(path)), context_(context) {}

    [[noreturn]] void fail(const toml::node& n, std::string_view key, const std::string& why) const;
    std::string dotted(std::string_view key) const;
    ReadContext& context() const { return context_; }
    const toml::table& table() const { return table_; }

    // The key's node, marked as used and as written (dotted), or nullptr.
    const toml::node* take(std::string_view key);
    // A key renamed by a release: marked used, a warning naming its new dotted
    // key(s) recorded, and those keys marked as written here.
    const toml::node* renamed(std::string_view old_key, std::initializer_list<std::string_view> new_keys);
    // A reader of a sub-table, or nullopt when the key is missing; a key that
    // is not a table is an error.
    std::optional<TableReader> subtable(std::string_view key);

    void str(std::string_view key, std::string& out);
    void boolean(std::string_view key, bool& out);
    void number(std::string_view key, double& out, double min, double max);
    template <class Int>
    void integer(std::string_view key, Int& out, std::int64_t min, std::int64_t max) {
        if (const auto* n = take(key)) out = static_cast<Int>(integer_value(*n, key, min, max));
    }

    void boolean_value(const toml::node& n, std::string_view key, bool& out) const;
    void number_value(const toml::node& n, std::string_view key, double& out, double min, double max) const;
    std::int64_t integer_value(const toml::node& n, std::string_view key, std::int64_t min,
                               std::int64_t max) const;
    // A string that must be one of `names`: its index.
    std::size_t choice_value(const toml::node& n, std::string_view key,
                             const std::vector<std::string_view>& names) const;

    void finish() const;

private:
    void mark_written(const std::string& dotted_key, const toml::node& n, std::string_view as);

    const toml::table& table_;
    std::string path_;
    ReadContext& context_;
    std::vector<std::string> used_;
};

// The readers of each table, one file each.
void read_daemon(TableReader r, DaemonSettings& d);
void read_replay(TableReader r, ReplaySettings& s);
void read_record(TableReader r, RecordSettings& s);
void read_sources(const toml::node& n, std::vector<SourceConfig>& out, const std::string& file);
void read_engine(TableReader r, engine::EngineConfig& e);   // [engine] and its module tables
void read_gnss(TableReader r, engine::GnssErrorModel& g);  // [engine.gnss]
void read_time(TableReader r, engine::ClockMapperConfig& t);  // [engine.time]
// [time], the old place of [engine.time] with keys in other units: read for
// one release, each key with a warning naming its new key.
void read_legacy_time(TableReader r, engine::ClockMapperConfig& t);
void read_wifi(TableReader r, engine::WifiChainConfig& w);  // [engine.wifi] and its sub-tables

}  // namespace seampos::daemon::config_detail
