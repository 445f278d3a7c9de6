// Everything the WiFi chain holds about one AP, in one object: the record it
// publishes (the AP map entry) and the estimators that feed it. WifiChain
// keeps one ApState per BSSID (engine/wifi/chain.hpp), so what belongs to an
// AP is created, found and dropped together.
#pragma once

#include <cstddef>
#include <cstdint>
#include <iterator>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "engine/wifi/ap_tracker.hpp"
#include "engine/wifi/ftm/ftm_locator.hpp"
#include "engine/wifi/shared_clock.hpp"
#include "engine/wifi/sync.hpp"
#include "engine/wifi/waploc.hpp"
#include "hal/time.hpp"
#include "hal/wifi.hpp"

namespace seampos::engine {

// Which estimate ApRecord::location holds (FTM: docs/wifi-ftm-engine.md).
enum class ApLocationSource : std::uint8_t { BeaconToa, Ftm };

// One AP as the engine knows it (the daemon maps it onto its ApMapEntry).
struct ApRecord {
    hal::MacAddress bssid{};
    std::string ssid;
    std::optional<int> freq_mhz;
    std::uint64_t beacons = 0;                // heard by any device of this engine
    std::uint64_t observations = 0;           // pseudoranges given to the locator (own + peers')
    std::optional<hal::UtcTime> last_heard_utc;
    ApSolution location;                      // .valid once located (engine/waploc)
    std::optional<ApClockState> clock;        // engine/sync, from this engine's own beacons
    std::vector<std::string> devices;         // ids whose observations contributed, sorted
    bool loaded = false;                      // came from a stored map (load_ap), not yet re-solved
    std::uint64_t revision = 0;               // the chain's revision when this record last changed
    // FTM: the FTM locator's latest solution; location_source says whether
    // `location` holds beacon TOA (waploc, or a stored entry) or the FTM position.
    std::optional<FtmApSolution> ftm;
    ApLocationSource location_source = ApLocationSource::BeaconToa;
    bool synced_contradicted = false;         // configured as UTC-synced, but its clock is far from UTC
};

// One AP: its record and, as they come to exist, its estimators.
struct ApState {
    ApRecord record;
    std::optional<ApClockSync> sync;                 // from this engine's own beacons (engine/wifi/sync)
    std::optional<ApLocator> locator;                // beacon TOA, own and peers' pseudoranges (waploc)
    std::optional<ApTracker> tracker;                // after a lock (track_after_lock)
    std::optional<SharedClockMessage> shared_clock;  // its data on a shared reference's offset
    std::optional<hal::UtcTime> pending_solve;       // latest observation not solved yet
    std::optional<FtmLocator> ftm_locator;           // FTM ranges (engine/wifi/ftm)
};

// A read-only view of the chain's AP records in bssid order, iterated as
// (bssid, record) pairs: `for (const auto& [bssid, rec] : chain.aps())`.
class ApRecords {
public:
    using Map = std::map<hal::MacAddress, ApState>;

    class iterator {
    public:
        using value_type = std::pair<const hal::MacAddress&, const ApRecord&>;
        using difference_type = std::ptrdiff_t;
        iterator() = default;
        explicit iterator(Map::const_iterator it) : it_(it) {}
        value_type operator*() const { return {it_->first, it_->second.record}; }
        iterator& operator++() {
            ++it_;
            return *this;
        }
        iterator operator++(int) {
            iterator old = *this;
            ++it_;
            return old;
        }
        bool operator==(const iterator&) const = default;

    private:
        Map::const_iterator it_;
    };

    explicit ApRecords(const Map& map) : map_(&map) {}
    iterator begin() const { return iterator(map_->begin()); }
    iterator end() const { return iterator(map_->end()); }
    std::size_t size() const { return map_->size(); }
    bool empty() const { return map_->empty(); }
    bool contains(const hal::MacAddress& bssid) const { return map_->contains(bssid); }
    // Throws std::out_of_range for an AP the chain never heard of.
    const ApRecord& at(const hal::MacAddress& bssid) const { return map_->at(bssid).record; }

private:
    const Map* map_;
};

}  // namespace seampos::engine
