// The AP map on disk: one SQLite database in WAL mode (docs/ap-map.md).
//
// Guarantees: an entry whose upsert() returned is committed and survives the
// daemon being killed (SIGKILL) at any moment, and a power loss too
// (synchronous=FULL; see the doc for why not NORMAL). A file that is not an
// SQLite database or fails its integrity check is renamed aside to
// "<file>.corrupt-<UTC>" and a new empty map starts; a map written by a newer
// seampos (user_version above ours) is refused and left untouched. No method
// throws: errors are logged, counted and kept in last_error(), because a broken
// map must never take the positioning daemon down with it.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "daemon/apmap/ap_map.hpp"
#include "hal/counter_list.hpp"

struct sqlite3;
struct sqlite3_stmt;

namespace seampos::daemon {

// PRAGMA user_version of the schema this build writes.
inline constexpr int kApMapSchemaVersion = 1;

struct ApMapStoreCounters {
    std::uint64_t loaded = 0;          // entries read at open
    std::uint64_t bad_rows = 0;        // rows that could not be read back (skipped)
    std::uint64_t commits = 0;         // upsert transactions committed
    std::uint64_t upserted = 0;        // entries in them
    std::uint64_t rejected = 0;        // entries refused by validate_entry
    std::uint64_t errors = 0;          // SQLite errors (open, write, commit)
    std::uint64_t set_aside = 0;       // corrupt files renamed aside
};

// Named store_* because STATUS shows them beside the sync's in one ap_map.counters.
inline hal::CounterList list_counters(const ApMapStoreCounters& c) {
    return {{"store_loaded", c.loaded, "entries read from the file at open"},
            {"store_bad_rows", c.bad_rows, "rows that could not be read back (skipped)"},
            {"store_commits", c.commits, "upsert transactions committed"},
            {"store_upserted", c.upserted, "entries in them"},
            {"store_rejected", c.rejected, "entries refused by validation"},
            {"store_errors", c.errors, "SQLite errors (open, write, commit)"},
            {"store_set_aside", c.set_aside, "corrupt files renamed aside"}};
}

enum class ApMapOpenState : std::uint8_t {
    Open,         // usable
    Refused,      // newer schema or a foreign database: left untouched, not usable
    Failed,       // could not open or create (permissions, disk, ...): not usable
};

class ApMapStore {
public:
    // The UTC time for the "<file>.corrupt-<UTC>" name; the system clock by default.
    using UtcNow = std::function<std::int64_t()>;

    // Opens or creates `file` and loads every entry. Never throws; see state().
    explicit ApMapStore(std::filesystem::path file, UtcNow utc_now = {});
    ~ApMapStore();
    ApMapStore(const ApMapStore&) = delete;
    ApMapStore& operator=(const ApMapStore&) = delete;

    ApMapOpenState state() const { return state_; }
    bool is_open() const { return state_ == ApMapOpenState::Open; }
    // Every entry as loaded at open plus what was committed since, in bssid order.
    const std::vector<ApMapEntry>& entries() const { return entries_; }
    std::optional<ApMapEntry> find(const hal::MacAddress& bssid) const;

    // Inserts or replaces the entries (by bssid) in one transaction. Each gets
    // the next store-wide revision, written back into `batch`. Returns the last
    // revision committed, or nothing (nothing of the batch written) on an error
    // or when an entry fails validate_entry.
    std::optional<std::uint64_t> upsert(std::span<ApMapEntry> batch);
    std::optional<std::uint64_t> upsert(ApMapEntry& entry);

    std::uint64_t last_revision() const { return last_revision_; }
    const std::string& last_error() const { return last_error_; }
    // Where a corrupt file went, when one was set aside at open.
    const std::optional<std::filesystem::path>& set_aside_path() const { return set_aside_; }
    const ApMapStoreCounters& counters() const { return counters_; }
    const std::filesystem::path& file() const { return file_; }

    // The name a corrupt file is renamed to: "<file>.corrupt-YYYYMMDDTHHMMSSZ".
    static std::filesystem::path corrupt_name(const std::filesystem::path& file, std::int64_t utc_ns);

private:
    enum class Check : std::uint8_t { Good, Corrupt, Newer, Foreign, Failed };
    Check open_and_check();
    bool create_schema();
    bool configure();
    bool prepare();
    void load_all();
    void set_corrupt_file_aside();
    bool write_one(const ApMapEntry& e);
    void close_db();
    void fail(const std::string& what);
    void merge_into_memory(std::span<const ApMapEntry> batch);

    std::filesystem::path file_;
    UtcNow utc_now_;
    sqlite3* db_ = nullptr;
    sqlite3_stmt* upsert_stmt_ = nullptr;
    ApMapOpenState state_ = ApMapOpenState::Failed;
    std::vector<ApMapEntry> entries_;
    std::uint64_t last_revision_ = 0;
    std::string last_error_;
    std::optional<std::filesystem::path> set_aside_;
    ApMapStoreCounters counters_;
};

}  // namespace seampos::daemon
