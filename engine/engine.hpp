// Top of the pure engine: measurements in, one EngineOutput out per measurement
// (engine/core/output.hpp). Deterministic: the same measurement sequence gives
// the same outputs and clock mappings, bit for bit. No I/O, no clocks.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "engine/core/arbiter.hpp"
#include "engine/core/fix.hpp"
#include "engine/core/frame.hpp"
#include "engine/core/gnss_fix.hpp"
#include "engine/core/output.hpp"
#include "engine/core/peer.hpp"
#include "engine/time/clock_mapper.hpp"
#include "engine/wifi/chain.hpp"
#include "hal/counter_list.hpp"
#include "hal/measurement.hpp"

namespace seampos::engine {

struct EngineConfig {
    std::optional<Geodetic> origin;  // local frame anchor; first good fix when empty
    GnssErrorModel gnss;
    ClockMapperConfig time;          // every device's monotonic → UTC mapper (docs/time.md)
    WifiChainConfig wifi;            // AP sync, AP location, WiFi positioning (docs/wifi-chain.md)

    bool operator==(const EngineConfig&) const = default;
    // Every module's rules across its fields: the first one broken (its field
    // path from here, e.g. "wifi.ftm.locator.fix_error_correlation_s"), or nothing.
    std::optional<ConfigProblem> validate() const;
};

struct EngineCounters {
    std::uint64_t measurements = 0;
    std::uint64_t fixes = 0;
    std::uint64_t gnss_without_position = 0;  // epochs with no usable lat/lon (no fix)
    std::uint64_t gnss_without_time = 0;      // epochs without a dated UTC time: mapper not fed
    std::uint64_t peer_sent = 0;              // peer messages put in the outputs
    std::uint64_t peer_received = 0;          // accepted peer messages
    std::uint64_t peer_dropped = 0;           // unknown version or a sequence already seen (replay)
    std::uint64_t wifi_fixes = 0;             // published fixes with source wifi
};

inline hal::CounterList list_counters(const EngineCounters& c) {
    return {{"measurements", c.measurements, "measurements given to the engine"},
            {"fixes", c.fixes, "fixes published (GNSS and WiFi)"},
            {"gnss_without_position", c.gnss_without_position, "GNSS epochs with no usable position: no fix"},
            {"gnss_without_time", c.gnss_without_time, "GNSS epochs without a dated UTC time: the clock is not fed"},
            {"peer_sent", c.peer_sent, "messages published on the peer link"},
            {"peer_received", c.peer_received, "peer messages accepted"},
            {"peer_dropped", c.peer_dropped, "peer messages dropped: unknown version or a sequence already seen"},
            {"wifi_fixes", c.wifi_fixes, "published fixes with source wifi"}};
}

class Engine final : public PeerReceiver {
public:
    explicit Engine(EngineConfig config);
    // The published fix, every candidate, the peer messages and the outcome of m.
    EngineOutput on_measurement(const hal::Measurement& m);
    const std::optional<LocalFrame>& frame() const { return frame_; }
    const EngineCounters& counters() const { return counters_; }

    // The clock mapper of one device (created by its first PPS edge or dated
    // GNSS epoch), or nullptr. PPS edges and GNSS fixes pair by device id.
    const ClockMapper* clock(const std::string& device) const;
    // Its current mapping, when it has one.
    std::optional<ClockMapping> clock_mapping(const std::string& device) const;
    // Every device's mapper, ordered by device id.
    const std::map<std::string, ClockMapper>& clocks() const { return clocks_; }

    // A peer's message, from the link (what the peer's EngineOutput::peer_messages
    // held). Keeps the newest GNSS fix of each peer.
    void on_peer_message(const PeerMessage& message) override;
    // The WiFi module: AP map, per-AP sync and locator, counters.
    const WifiChain& wifi() const { return wifi_; }
    // A stored AP (the daemon's map at start-up); see WifiChain::load_ap.
    void load_ap(const StoredAp& stored) { wifi_.load_ap(stored); }

    // The latest GNSS fix of every peer heard from, by sender id.
    const std::map<std::string, PeerGnssFix>& peer_fixes() const { return peer_fixes_; }

private:
    // One handler per hal::Measurement alternative and no catch-all: a new
    // measurement type fails to compile in on_measurement until it is handled.
    EngineOutput on(const hal::GnssFix& g);
    EngineOutput on(const hal::GnssSky& sky);
    EngineOutput on(const hal::PpsEdge& edge);
    EngineOutput on(const hal::SourceEvent& event);
    EngineOutput on(const hal::ImuSample& imu);
    EngineOutput on(const hal::WifiBeacon& b);
    EngineOutput on(const hal::WifiRange& r);

    std::optional<Fix> gnss_fix(const hal::GnssFix& g);
    EngineOutput arbitrate_wifi(WifiOutput wifi, MeasurementOutcome not_used);
    void publish_fix(const Fix& fix, EngineOutput& out);
    void share_observations(const std::string& device, std::vector<PeerApObservation> observations,
                            EngineOutput& out);
    void send(PeerMessage message, EngineOutput& out);
    ClockMapper& clock_of(const std::string& device);

    EngineConfig config_;
    std::optional<LocalFrame> frame_;
    GnssFixBuilder gnss_fix_;
    Arbiter arbiter_;
    EngineCounters counters_;
    std::map<std::string, ClockMapper> clocks_;
    std::uint64_t peer_sequence_ = 0;
    std::map<std::string, std::uint64_t> peer_last_sequence_;  // by sender
    std::map<std::string, PeerGnssFix> peer_fixes_;
    WifiChain wifi_;
};

}  // namespace seampos::engine
