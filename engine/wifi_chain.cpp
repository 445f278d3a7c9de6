#include "engine/wifi_chain.hpp"

#include <stdexcept>

namespace seampos::engine {

const char* to_string(RxTimestampClock c) {
    switch (c) {
        case RxTimestampClock::Auto: return "auto";
        case RxTimestampClock::Utc: return "utc";
        case RxTimestampClock::Monotonic: return "monotonic";
        case RxTimestampClock::Ignore: return "ignore";
    }
    return "?";
}

WifiChainConfig waploc_thesis_test(int test, WifiChainConfig base) {
    if (test < 1 || test > 4) throw std::invalid_argument("Table 4-1 has tests 1-4");
    const bool keep_first = test == 1 || test == 3;
    base.locator.policy = keep_first ? ReferencePolicy::KeepFirst : ReferencePolicy::ReplaceByHdop;
    base.locator.max_references = keep_first ? 3 : 7;
    const bool resync = test >= 3;
    base.locator.clock_window_s = resync ? 10.0 : 0.0;
    base.sync.resync_interval_s = resync ? 10.0 : 0.0;
    return base;
}

WifiChain::WifiChain(WifiChainConfig config) : config_(std::move(config)) {}

// Implementation lands with the engine wiring (stub: nothing is located yet).
WifiOutput WifiChain::on_beacon(const hal::WifiBeacon&, const std::optional<ClockMapping>&,
                                const std::optional<LocalFrame>&) {
    ++counters_.beacons;
    return {};
}
void WifiChain::on_gnss_fix(const Fix&) {}
void WifiChain::on_range(const hal::WifiRange&, const std::optional<ClockMapping>&) { ++counters_.ranges; }
void WifiChain::on_peer_observation(const std::string&, const PeerApObservation&, const LocalFrame&) {}
void WifiChain::load_ap(const StoredAp& stored) { pending_loads_.push_back(stored); }

std::vector<ApRecord> WifiChain::changed_since(std::uint64_t revision) const {
    std::vector<ApRecord> out;
    for (const auto& [bssid, r] : records_) {
        if (r.revision > revision) out.push_back(r);
    }
    return out;
}

const ApLocator* WifiChain::locator(const hal::MacAddress& bssid) const {
    const auto it = locators_.find(bssid);
    return it == locators_.end() ? nullptr : &it->second;
}

const ApClockSync* WifiChain::sync(const hal::MacAddress& bssid) const {
    const auto it = syncs_.find(bssid);
    return it == syncs_.end() ? nullptr : &it->second;
}

}  // namespace seampos::engine
