// engine/wifi_chain: the WiFi module of the engine. It turns beacons (and FTM
// ranges) into the AP map and, from the map, into device fixes:
//   beacon → receive time in UTC (radiotap timestamp or kernel time through
//   the device's ClockMapper) → per-AP clock sync (engine/sync) → pseudorange
//   at the device's GNSS position (own fixes, and peers' observations over the
//   peer link) → per-AP locator (engine/waploc) → AP map record;
//   synced ranges to located APs → device position (engine/wifi_position).
// Pure and deterministic like the rest of engine/; see docs/wifi-chain.md.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <deque>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "engine/wifi/ap_state.hpp"
#include "engine/wifi/ap_tracker.hpp"
#include "engine/core/fix.hpp"
#include "engine/wifi/ftm/ftm_locator.hpp"
#include "engine/core/frame.hpp"
#include "engine/core/peer.hpp"
#include "engine/wifi/shared_clock.hpp"
#include "engine/wifi/sync.hpp"
#include "engine/core/clock_mapping.hpp"
#include "engine/core/config_problem.hpp"
#include "engine/wifi/waploc.hpp"
#include "engine/wifi/position.hpp"
#include "hal/wifi.hpp"
#include "hal/counter_list.hpp"
#include "hal/time.hpp"

namespace seampos::engine {

// A walking receiver's radial speed: what an AP clock rate measured with the
// range unknown also holds (docs/sync.md), as a 1σ on the locator's drift prior.
inline constexpr double kWalkingRadialSpeedMps = 2.0;

// Which clock the radiotap timestamp field (22) counts in.
enum class RxTimestampClock : std::uint8_t {
    Auto,       // UTC when within 10 ms of the mapped kernel time, monotonic when within
                // 10 ms of the kernel time itself, else not used (the radio's own clock)
    Utc,        // a GNSS-disciplined radio (the thesis's phone; the simulator's thesis model)
    Monotonic,  // the host's CLOCK_MONOTONIC
    Ignore,     // always the kernel receive time
};
const char* to_string(RxTimestampClock c);

// FTM (802.11mc ranges; engine/wifi/chain_ftm.cpp, docs/wifi-ftm-engine.md).
struct WifiFtmConfig {
    bool enabled = true;
    FtmLocatorConfig locator;
    double max_range_sigma_m = 5.0;           // a reported spread above this is rejected
    double max_range_m = 500.0;               // and so is a range beyond this (or below -5 m)
    std::size_t min_position_aps = 3;         // 4 when a common device bias must be estimated

    bool operator==(const WifiFtmConfig&) const = default;
};

// APs whose clocks are set to UTC (PTP or GNSS at the AP; the thesis's §4.5.3
// WAPs "synchronised based on GNSS time"): waploc then takes their clock's
// offset from UTC as known to offset_sigma_ns instead of estimating it from
// nothing (engine/waploc ApOffsetPrior, docs/waploc.md).
struct SyncedApClocks {
    double offset_sigma_ns = 0.0;         // 0: no AP is taken as synced
    // 0: set once, then free-running (rate known to rate_sigma_ppb); > 0: held
    // by a servo, its error Gauss-Markov with this time constant.
    double correlation_s = 0.0;
    double rate_sigma_ppb = 1.0;
    std::vector<hal::MacAddress> bssids;  // empty: every AP
    // An AP whose T_rx − t_tx is further than this from 0 is not on UTC,
    // whatever the configuration says: no prior, counted (synced_contradicted).
    double max_offset_ns = 100e3;
    // Set-once clocks that all copy one reference (a network's time server):
    // they share its offset from UTC, and each AP learns it from the others'
    // data too (engine/shared_clock). reference_sigma_ns: each copy's error
    // against the reference. copy_interval_s: they copy it again every this
    // many s (0: once), departing from it by their own wander in between.
    bool shared_reference = false;
    double reference_sigma_ns = 1.0;
    double copy_interval_s = 0.0;

    bool operator==(const SyncedApClocks&) const = default;
};

struct WifiChainConfig {
    bool enabled = true;
    ApClockSyncConfig sync;
    ApLocatorConfig locator;
    WifiPositionConfig position;
    RxTimestampClock rx_clock = RxTimestampClock::Auto;
    double kernel_rx_sigma_ns = 100e3;        // kernel time as TOA: airtime + host latency
    double max_locating_sigma_ns = 1000.0;    // coarser timing syncs clocks but locates nothing
    double max_reference_sigma_m = 10.0;      // fixes with a larger horizontal 1σ are no reference
    double max_fix_gap_s = 1.5;               // beacons between fixes further apart are dropped
    double max_located_sigma_m = 15.0;        // a solution counts as a location below this 1σ (as max_ap_sigma_m) ...
    // ... and when no rival minimum (the mirror image across a straight walk)
    // comes within this much robust cost (≈ half a χ² of 9: a 3σ decision).
    double min_rival_cost_gap = 4.5;
    // ... and references this far (RMS) off their main line, unless a prior
    // placed the AP: on a straight walk the linearised σ beside the track is
    // not to be trusted (spurious minima on both sides).
    double min_located_cross_spread_m = 5.0;
    double max_ap_sigma_m = 15.0;             // APs used for positioning: horizontal 1σ below this
    std::size_t min_position_aps = 3;
    double position_interval_s = 1.0;         // one WiFi fix per this much UTC time
    double position_window_s = 0.5;           // the beacons of one fix: the latest this long
    double gnss_fresh_s = 2.0;                // GNSS this recent wins unless WiFi's σ is smaller
    bool share_observations = true;           // publish our pseudoranges on the peer link
    // After a good batch solve, an EKF (engine/ap_tracker) refines the AP and
    // follows its clock. Opt-in: on the Table 4-1 scenarios it did not beat the
    // batch solve yet (docs/wifi-chain.md).
    bool track_after_lock = false;
    ApTrackerConfig tracker;
    double lock_max_sigma_m = 5.0;            // lock: horizontal 1σ of the batch solution ...
    double lock_max_hdop = 4.0;               // ... its HDOP ...
    std::size_t lock_min_pseudoranges = 20;   // ... its size ...
    std::size_t lock_min_references = 5;      // ... (at most the locator's maximum) ...
    double lock_min_cross_spread_m = 5.0;     // ... and references well off one line (no mirror)
    WifiFtmConfig ftm;                        // FTM ranges (docs/wifi-ftm-engine.md)
    SyncedApClocks synced_aps;                // UTC-disciplined AP clocks as priors

    bool operator==(const WifiChainConfig&) const = default;
    // The rules across fields the chain relies on; the first one broken, or
    // nothing. One GNSS receiver's fix errors have one correlation time, so the
    // beacon and FTM locators must take the same fix_error_correlation_s.
    std::optional<ConfigProblem> validate() const;
};

// Whether a TOA solution counts as a location (AP map, socket, eval): valid,
// finite HDOP, σ_h ≤ max_located_sigma_m, and no close rival minimum.
bool counts_as_located(const ApSolution& solution, const WifiChainConfig& config);

// Whether the locator's latest solution has left the location a record holds:
// outside the 99 % ellipse (χ²₂ 9.21) of their summed covariances. The record
// then drops that location (WifiChainCounters::locations_withdrawn).
bool location_contradicted(const ApSolution& latest, const ApSolution& located);

// Thesis §4.5 Table 4-1 tests (1: 3 positions kept; 2: 7 positions, dynamic
// replacement; 3, 4: as 1, 2 with the AP re-synchronised every 10 s), applied
// on top of `base`. Throws std::invalid_argument for other numbers.
WifiChainConfig waploc_thesis_test(int test, WifiChainConfig base = {});

// An AP from a stored map: WGS84, so it does not depend on the local frame of
// the run that stored it.
struct StoredAp {
    hal::MacAddress bssid{};
    std::string ssid;
    double lat_deg = 0.0;
    double lon_deg = 0.0;
    double h_m = 0.0;                          // above the WGS84 ellipsoid
    Eigen::Matrix3d cov_enu_m2 = Eigen::Matrix3d::Identity();
    double hdop = 0.0;
    std::uint32_t reference_count = 0;
};

struct WifiCounters {
    std::uint64_t beacons = 0;
    std::uint64_t beacons_unmapped = 0;       // no clock mapping for the device yet
    std::uint64_t rx_timestamp_used = 0;      // TOA from the radiotap timestamp
    std::uint64_t rx_kernel_time_used = 0;    // TOA from the kernel receive time
    std::uint64_t too_coarse = 0;             // timing over max_locating_sigma_ns: not located
    std::uint64_t unpaired = 0;               // no GNSS fixes around the beacon
    std::uint64_t observations = 0;           // own pseudoranges given to a locator
    std::uint64_t peer_observations = 0;      // peers' pseudoranges given to a locator
    std::uint64_t ranges = 0;                 // FTM ranges received
    std::uint64_t position_attempts = 0;
    std::uint64_t positions = 0;              // WiFi fixes made
    std::uint64_t locks = 0;                  // batch solutions handed to the tracker
    std::uint64_t locations_withdrawn = 0;    // a record's location the locator moved away from
    std::uint64_t tracker_updates = 0;
    std::uint64_t tracker_gated = 0;
    std::uint64_t tracks_lost = 0;            // the tracker diverged: back to batch solving
    std::uint64_t synced_contradicted = 0;    // APs configured as synced whose clock is not near UTC
    std::uint64_t utc_clock_ranges = 0;       // positioning ranges from a servo-held AP clock taken as UTC
    std::uint64_t shared_clock_rejected = 0;  // other APs' offset messages dropped at the gate, each time (shared reference)
    std::uint64_t clock_carries_dropped = 0;  // carried AP clocks a new window's first beacon contradicted (carry_clock)
};

inline hal::CounterList list_counters(const WifiCounters& c) {
    return {{"beacons", c.beacons, "beacons heard"},
            {"beacons_unmapped", c.beacons_unmapped, "beacons from a device with no clock mapping yet"},
            {"rx_timestamp_used", c.rx_timestamp_used, "beacons timed by the radiotap timestamp"},
            {"rx_kernel_time_used", c.rx_kernel_time_used, "beacons timed by the kernel receive time"},
            {"too_coarse", c.too_coarse, "beacons timed coarser than max_locating_sigma_ns: sync only"},
            {"unpaired", c.unpaired, "beacons with no GNSS fixes around them"},
            {"observations", c.observations, "own pseudoranges given to an AP locator"},
            {"peer_observations", c.peer_observations, "peers' pseudoranges given to an AP locator"},
            {"ranges", c.ranges, "FTM ranges received"},
            {"position_attempts", c.position_attempts, "WiFi positioning solves tried"},
            {"positions", c.positions, "WiFi fixes made"},
            {"locks", c.locks, "batch AP solutions handed to the tracker"},
            {"locations_withdrawn", c.locations_withdrawn, "AP locations the locator moved away from"},
            {"tracker_updates", c.tracker_updates, "AP tracker updates"},
            {"tracker_gated", c.tracker_gated, "AP tracker updates rejected at the gate"},
            {"tracks_lost", c.tracks_lost, "AP trackers diverged: back to batch solving"},
            {"synced_contradicted", c.synced_contradicted, "APs configured as UTC-synced whose clock is not near UTC"},
            {"utc_clock_ranges", c.utc_clock_ranges, "positioning ranges from a servo-held AP clock taken as UTC"},
            {"shared_clock_rejected", c.shared_clock_rejected, "other APs' shared-reference offsets dropped at the gate"},
            {"clock_carries_dropped", c.clock_carries_dropped, "carried AP clocks a new window's first beacon contradicted"}};
}

// FTM's own counters (engine/wifi/chain_ftm.cpp).
struct FtmCounters {
    std::uint64_t ranges_used = 0;            // accepted (mapped to UTC, plausible)
    std::uint64_t rejected = 0;               // no clock mapping, or implausible range / spread
    std::uint64_t paired = 0;                 // given to an AP's FTM locator at a GNSS position
    std::uint64_t unpaired = 0;               // no good GNSS fixes around it: positioning only
    std::uint64_t outliers = 0;               // outlier_count summed over the published solutions
    std::uint64_t aps_located = 0;            // records whose location came to be the FTM one
    std::uint64_t position_attempts = 0;
    std::uint64_t positions = 0;              // WiFi fixes from FTM ranges
};

inline hal::CounterList list_counters(const FtmCounters& c) {
    return {{"ranges_used", c.ranges_used, "FTM ranges accepted (mapped to UTC, plausible)"},
            {"rejected", c.rejected, "FTM ranges without a clock mapping, or of implausible range or spread"},
            {"paired", c.paired, "FTM ranges given to an AP's FTM locator at a GNSS position"},
            {"unpaired", c.unpaired, "FTM ranges with no good GNSS fixes around them: positioning only"},
            {"outliers", c.outliers, "outliers summed over the published FTM AP solutions"},
            {"aps_located", c.aps_located, "APs whose location came to be the FTM one"},
            {"position_attempts", c.position_attempts, "FTM positioning solves tried"},
            {"positions", c.positions, "WiFi fixes from FTM ranges"}};
}

// What a beacon gives back to the engine.
struct WifiOutput {
    bool used = false;                               // timed and kept (the engine's outcome)
    std::optional<Fix> fix;                          // a WiFi position candidate
};

class WifiChain {
public:
    explicit WifiChain(WifiChainConfig config = {});

    // A beacon with its device's clock mapping (nullopt: not mapped yet).
    WifiOutput on_beacon(const hal::WifiBeacon& beacon, const std::optional<ClockMapping>& mapping,
                         const std::optional<LocalFrame>& frame);
    // One of this engine's own GNSS fixes: the beacons since the previous fix
    // become pseudoranges at the interpolated positions. Returns them for the
    // peer link (empty unless share_observations).
    std::vector<PeerApObservation> on_gnss_fix(const Fix& fix, const LocalFrame& frame);
    // An FTM range (engine/wifi/chain_ftm.cpp): paired with the device's
    // position at its next GNSS fix; may give a WiFi fix from FTM ranges.
    WifiOutput on_range(const hal::WifiRange& range, const std::optional<ClockMapping>& mapping);
    // A peer's pseudorange (its position in WGS84, converted with `frame`).
    void on_peer_observation(const std::string& sender, const PeerApObservation& obs,
                             const LocalFrame& frame);
    // A stored AP (e.g. from the daemon's map at start-up): its position becomes
    // the locator's prior, so the device can position from it before re-locating.
    // Held until `frame` exists (the engine passes it on every call).
    void load_ap(const StoredAp& stored);

    // Every AP's record, in bssid order.
    ApRecords aps() const { return ApRecords(aps_); }
    // Records changed after `revision` (the daemon persists these), bssid order.
    std::vector<ApRecord> changed_since(std::uint64_t revision) const;
    std::uint64_t revision() const { return revision_; }
    const ApLocator* locator(const hal::MacAddress& bssid) const;
    const ApClockSync* sync(const hal::MacAddress& bssid) const;
    const ApTracker* tracker(const hal::MacAddress& bssid) const;
    const WifiCounters& counters() const { return counters_; }
    const WifiChainConfig& config() const { return config_; }
    const FtmLocator* ftm_locator(const hal::MacAddress& bssid) const;
    const FtmCounters& ftm_counters() const { return ftm_counters_; }

private:
    // A device's GNSS fix as a reference candidate.
    struct TimedFix {
        hal::UtcTime t_utc;
        Eigen::Vector3d enu_m = Eigen::Vector3d::Zero();
        Eigen::Matrix3d cov_enu_m2 = Eigen::Matrix3d::Identity();
    };
    struct WaitingBeacon {           // heard after the latest fix: paired at the next one
        hal::MacAddress bssid{};
        BeaconTiming timing;
    };
    struct RecentRange {             // a synced range for the next position
        hal::MacAddress bssid{};
        hal::UtcTime t_utc;
        ApRangeInput range;
        bool common_clock = false;   // the receive time went through the device's mapper
    };
    struct FtmRange {                // an FTM range waiting for its pairing or positioning
        hal::MacAddress bssid{};
        hal::MonoTime t_mono;
        hal::UtcTime t_utc;
        double range_m = 0.0;
        double var_m2 = 0.0;
    };
    struct FtmDeviceState {
        bool heard = false;            // this device has sent FTM ranges
        std::deque<FtmRange> waiting;  // for the next GNSS fix
        std::deque<FtmRange> recent;   // the latest per AP, for positioning
    };
    struct DeviceState {
        std::deque<TimedFix> fixes;  // the latest two
        std::deque<WaitingBeacon> waiting;
        std::deque<RecentRange> recent;
        FtmDeviceState ftm;          // engine/wifi/chain_ftm.cpp
        std::optional<hal::UtcTime> last_position_utc;
        std::optional<Eigen::Vector2d> last_en_m;  // the latest fix of any source, a start
        double last_up_m = 0.0;                    // the latest GNSS height: the assumed one
    };

    ApState& ap_state(const hal::MacAddress& bssid);  // created, with its record, on first use
    const ApState* find_ap(const hal::MacAddress& bssid) const;
    ApRecord& record_of(const hal::WifiBeacon& beacon);
    std::optional<BeaconTiming> receive_timing(const hal::WifiBeacon& beacon, const ClockMapping& mapping,
                                               bool& common_clock);
    bool located_for_use(const hal::MacAddress& bssid) const;
    std::optional<Eigen::Vector3d> position_at(const DeviceState& dev, hal::UtcTime t) const;
    void update_sync(const hal::MacAddress& bssid, const DeviceState& dev, BeaconTiming timing);
    void remember_range(const hal::MacAddress& bssid, DeviceState& dev, const BeaconTiming& timing,
                        bool common_clock);
    std::optional<Fix> try_position(const std::string& device, DeviceState& dev, const LocalFrame& frame,
                                    hal::MonoTime t_mono, hal::UtcTime t_utc);
    ApObservation observation(const std::string& device, const WaitingBeacon& w, const TimedFix& before,
                              const TimedFix& after) const;
    void locate(const hal::MacAddress& bssid, const ApObservation& obs);
    void apply_drift_prior(const hal::MacAddress& bssid, ApLocator& locator) const;
    bool configured_synced(const hal::MacAddress& bssid) const;
    std::optional<ApRangeInput> held_utc_range(const hal::MacAddress& bssid, const BeaconTiming& timing);
    void apply_clock_priors(const hal::MacAddress& bssid, ApLocator& locator);
    ApOffsetPrior synced_offset_prior(const hal::MacAddress& bssid, const ApLocator& locator);
    void remember_shared_clock(const hal::MacAddress& bssid, const ApSolution& solution);
    void solve_changed();
    void maybe_lock(const hal::MacAddress& bssid, const ApSolution& solution, hal::UtcTime t);
    bool tracking(const hal::MacAddress& bssid) const;
    void apply_loads(const LocalFrame& frame);
    void touch(ApRecord& record) { record.revision = ++revision_; }

    // FTM (engine/wifi/chain_ftm.cpp)
    void ftm_on_gnss_fix(const std::string& device, const LocalFrame& frame);
    void ftm_pair(const std::string& device, const FtmRange& r, const TimedFix& before, const TimedFix& after);
    void ftm_publish(ApState& ap);
    std::optional<Fix> ftm_position(const std::string& device, const FtmRange& latest);
    std::vector<ApRangeInput> ftm_inputs(const std::string& device, const FtmDeviceState& st,
                                         hal::UtcTime t_utc, bool& with_bias) const;


    WifiChainConfig config_;
    WifiCounters counters_;
    FtmCounters ftm_counters_;
    std::map<hal::MacAddress, ApState> aps_;  // everything known of each AP
    std::map<std::string, DeviceState> devices_;
    std::optional<LocalFrame> ftm_frame_;     // the frame FTM fixes are published in
    std::vector<StoredAp> pending_loads_;     // waiting for the local frame
    std::uint64_t revision_ = 0;
    hal::UtcTime last_peer_solve_;
};

}  // namespace seampos::engine
