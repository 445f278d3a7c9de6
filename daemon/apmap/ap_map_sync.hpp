// The bridge between the engine's WiFi module (engine/wifi_chain) and the AP
// map on disk (ap_map_store): stored APs go into the engine at start-up as
// priors, the engine's changed records come back out as ApMapEntry and are
// committed in one transaction at most once per second. docs/ap-map.md
// ("In the daemon") says what "committed" means then.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "daemon/apmap/ap_map.hpp"
#include "daemon/apmap/ap_map_store.hpp"
#include "daemon/config/config.hpp"
#include "engine/engine.hpp"

namespace seampos::daemon {

// One engine record as a map entry. The position (ENU from the record, WGS84
// through `frame`) only when the record is located and the frame exists; the
// clock only when engine/sync has a state. updated_utc_ns is the last time the
// AP was heard (data time, so a replay gives the same entries every run);
// revision stays 0 (the store assigns it).
ApMapEntry entry_from_record(const engine::ApRecord& record, const std::optional<engine::LocalFrame>& frame);

// An entry as the engine's prior; nothing without a position.
std::optional<engine::StoredAp> stored_ap_from_entry(const ApMapEntry& entry);

// `live` (from the engine) over `stored` (from the map): the live position when
// it has one, else the stored one (with its hdop and counts); the same for the
// clock; devices are the union; the later updated time. Revision: the stored one.
ApMapEntry merge_entry(const ApMapEntry& stored, const ApMapEntry& live);

// Both lists sorted by bssid; the result too (bssid order, as encode_apmap sends).
std::vector<ApMapEntry> merge_entries(const std::vector<ApMapEntry>& stored,
                                      const std::vector<ApMapEntry>& live);

struct ApMapSyncCounters {
    std::uint64_t given_to_engine = 0;   // stored entries handed to Engine::load_ap
    std::uint64_t commits = 0;           // commit() calls that wrote a batch
    std::uint64_t committed_entries = 0;
    std::uint64_t failed_commits = 0;    // the store refused or failed: retried next time
    std::uint64_t invalid_records = 0;   // records validate_entry refused (never written)
};

inline hal::CounterList list_counters(const ApMapSyncCounters& c) {
    return {{"given_to_engine", c.given_to_engine, "stored entries handed to the engine at start-up"},
            {"commits", c.commits, "commits that wrote a batch"},
            {"committed_entries", c.committed_entries, "entries in those commits"},
            {"failed_commits", c.failed_commits, "commits the store refused or failed: retried next time"},
            {"invalid_records", c.invalid_records, "AP records refused by validation (never written)"}};
}

class ApMapSync {
public:
    // `file` empty: no persistence (the map lives in the engine only). When
    // `file` is the built-in default and its folder does not exist, the map is
    // off too, with one info line: a user's replay must not need /var/lib.
    ApMapSync(const std::string& file, bool file_given);

    // Gives every stored entry with a position to the engine (Engine::load_ap)
    // and restarts the change tracking: call at start-up and whenever the
    // engine is rebuilt (SIGHUP).
    void attach(engine::Engine& engine);
    // Writes what the engine changed since the last commit, in one transaction.
    // Returns the number of entries committed (0: nothing to do, or it failed
    // and the same changes are tried again next time).
    std::size_t commit(const engine::Engine& engine);
    // Whether the engine has changes not yet committed.
    bool has_pending(const engine::Engine& engine) const { return engine.wifi().revision() != seen_revision_; }

    // The current map: the engine's records merged over the stored entries.
    std::vector<ApMapEntry> current(const engine::Engine& engine) const;

    const ApMapStore* store() const { return store_.get(); }
    const ApMapSyncCounters& counters() const { return counters_; }
    // "off", "open", "refused" or "failed", for STATUS.
    std::string state() const;
    const std::string& file() const { return file_; }

private:
    std::vector<ApMapEntry> stored() const;

    std::string file_;
    std::unique_ptr<ApMapStore> store_;
    std::uint64_t seen_revision_ = 0;   // the engine's WiFi revision committed last
    ApMapSyncCounters counters_;
};

}  // namespace seampos::daemon
