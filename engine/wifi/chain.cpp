#include "engine/wifi/chain.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace seampos::engine {

namespace {

// How close the radiotap timestamp must be to the kernel time (raw, or mapped
// to UTC) to be taken as that clock: airtime (≤ 3 ms for a long 1 Mb/s
// beacon) plus host latency fit well inside; another clock is years away.
constexpr std::int64_t kSameClockNs = 10'000'000;
constexpr std::size_t kMaxWaiting = 4096;
// Ranges kept for the next position: a 0.5 s window of 100 beacons/s is 50; the
// cap bounds memory when receive times go backwards and nothing ages out.
constexpr std::size_t kMaxRecentRanges = 1024;

double unit_ns(std::uint8_t unit) {
    switch (unit) {
        case 0: return 1e6;   // ms
        case 1: return 1e3;   // us
        default: return 1.0;  // 2 (spec) and 3 (Linux): ns
    }
}

// The radio's declared accuracy, else its resolution's quantisation.
double radio_sigma_ns(const hal::RadiotapTimestamp& ts) {
    const double u = unit_ns(ts.unit);
    if (ts.accuracy) return std::max(static_cast<double>(*ts.accuracy) * u, u / std::sqrt(12.0));
    return u / std::sqrt(12.0);
}

}  // namespace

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
    // Keep-first never revisits its choice: positions 1 s apart on one walk
    // would pin it to a few metres of line, and a triangle narrower than this
    // leaves the mirror open under the clock's wander (docs/wifi-chain.md).
    if (keep_first) {
        base.locator.min_reference_spacing_m = std::max(base.locator.min_reference_spacing_m, 30.0);
        base.locator.min_cross_spread_m = std::max(base.locator.min_cross_spread_m, 10.0);
    }
    // Tests 1-2: one clock line b0 + b1·t for the run. Tests 3-4 re-synchronise
    // the AP clock every 10 s: the sync filter restarts and waploc starts a new
    // clock window, carrying the position as a prior (docs/waploc.md).
    const bool resync = test >= 3;
    base.track_after_lock = false;
    base.ftm.enabled = false;  // Table 4-1 is beacon TOA only
    base.locator.clock_window_s = resync ? 10.0 : 0.0;
    base.sync.resync_interval_s = resync ? 10.0 : 0.0;
    return base;
}

std::optional<ConfigProblem> WifiChainConfig::validate() const {
    if (ftm.locator.fix_error_correlation_s != locator.fix_error_correlation_s) {
        std::ostringstream why;
        why << "is " << ftm.locator.fix_error_correlation_s << " s but locator.fix_error_correlation_s is "
            << locator.fix_error_correlation_s
            << " s: one GNSS receiver's fix errors have one correlation time; set both alike";
        return ConfigProblem{"ftm.locator.fix_error_correlation_s", why.str()};
    }
    return std::nullopt;
}

WifiChain::WifiChain(WifiChainConfig config) : config_(std::move(config)) {}

ApState& WifiChain::ap_state(const hal::MacAddress& bssid) {
    ApState& ap = aps_[bssid];
    ap.record.bssid = bssid;
    return ap;
}

const ApState* WifiChain::find_ap(const hal::MacAddress& bssid) const {
    const auto it = aps_.find(bssid);
    return it == aps_.end() ? nullptr : &it->second;
}

ApRecord& WifiChain::record_of(const hal::WifiBeacon& beacon) {
    ApRecord& r = ap_state(beacon.bssid).record;
    if (!beacon.ssid.empty()) r.ssid = beacon.ssid;
    if (beacon.freq_mhz) r.freq_mhz = beacon.freq_mhz;
    ++r.beacons;
    return r;
}

// The beacon's receive time in UTC: the radio's own timestamp when it counts
// a clock we can place (UTC directly, or CLOCK_MONOTONIC through the mapper),
// else the kernel's receive time with its airtime and latency spread.
std::optional<BeaconTiming> WifiChain::receive_timing(const hal::WifiBeacon& beacon,
                                                      const ClockMapping& mapping, bool& common_clock) {
    auto timing = beacon_timing(beacon, mapping);
    if (!timing) return std::nullopt;
    common_clock = true;
    const std::int64_t kernel_utc = hal::to_ns(timing->t_rx_utc);
    const std::int64_t kernel_mono = hal::to_ns(beacon.t_rx);
    RxTimestampClock clock = RxTimestampClock::Ignore;
    if (beacon.rx_timestamp && config_.rx_clock != RxTimestampClock::Ignore) {
        const std::int64_t ts = beacon.rx_timestamp->value_ns;
        clock = config_.rx_clock;
        if (clock == RxTimestampClock::Auto) {
            clock = std::abs(ts - kernel_utc) < kSameClockNs    ? RxTimestampClock::Utc
                    : std::abs(ts - kernel_mono) < kSameClockNs ? RxTimestampClock::Monotonic
                                                                : RxTimestampClock::Ignore;
        }
    }
    if (clock == RxTimestampClock::Utc) {
        timing->t_rx_utc = hal::utc_from_ns(beacon.rx_timestamp->value_ns);
        timing->t_rx_sigma_ns = radio_sigma_ns(*beacon.rx_timestamp);
        common_clock = false;  // a GNSS-disciplined radio: no device clock in between
    } else if (clock == RxTimestampClock::Monotonic) {
        const MappedTime m = mapping.map(hal::mono_from_ns(beacon.rx_timestamp->value_ns));
        const double r = radio_sigma_ns(*beacon.rx_timestamp);
        timing->t_rx_utc = m.t_utc;
        timing->t_rx_sigma_ns = std::hypot(m.sigma_ns, r);
    } else {
        timing->t_rx_sigma_ns = std::hypot(timing->t_rx_sigma_ns, config_.kernel_rx_sigma_ns);
    }
    ++(clock == RxTimestampClock::Ignore ? counters_.rx_kernel_time_used : counters_.rx_timestamp_used);
    return timing;
}

bool WifiChain::located_for_use(const hal::MacAddress& bssid) const {
    const ApState* ap = find_ap(bssid);
    return ap != nullptr && ap->record.location.valid &&
           horizontal_sigma_m(ap->record.location.cov_enu_m2) <= config_.max_ap_sigma_m;
}

// The device's position at t from its latest two fixes (extrapolated with
// their velocity), when the latest is recent enough to trust.
std::optional<Eigen::Vector3d> WifiChain::position_at(const DeviceState& dev, hal::UtcTime t) const {
    if (dev.fixes.empty()) return std::nullopt;
    const TimedFix& last = dev.fixes.back();
    if (std::abs(hal::seconds_between(last.t_utc, t)) > config_.max_fix_gap_s) return std::nullopt;
    if (dev.fixes.size() < 2) return last.enu_m;
    const TimedFix& prev = dev.fixes.front();
    const double span_s = hal::seconds_between(prev.t_utc, last.t_utc);
    if (span_s <= 0.0 || span_s > config_.max_fix_gap_s) return last.enu_m;
    const Eigen::Vector3d v = (last.enu_m - prev.enu_m) / span_s;
    return last.enu_m + v * hal::seconds_between(last.t_utc, t);
}

// Sync runs only while the device is GNSS-disciplined and placed: then the
// propagation delay is known for a located AP (else the state holds it, and
// says so). Indoors the state is left alone and extrapolated.
void WifiChain::update_sync(const hal::MacAddress& bssid, const DeviceState& dev, BeaconTiming timing) {
    const auto pos = position_at(dev, timing.t_rx_utc);
    if (!pos) return;
    if (located_for_use(bssid)) {
        const ApSolution& ap = aps_.at(bssid).record.location;
        const Eigen::Vector3d los = *pos - ap.ap_enu_m;
        const double range = los.norm();
        const Eigen::Vector3d u = range > 0.0 ? Eigen::Vector3d(los / range) : Eigen::Vector3d::UnitX();
        const Eigen::Matrix3d cov = dev.fixes.back().cov_enu_m2 + ap.cov_enu_m2;
        timing.range_m = range;
        timing.range_sigma_m = std::sqrt(std::max(u.dot(cov * u), 0.0));
    }
    ApState& ap = ap_state(bssid);
    if (!ap.sync) ap.sync.emplace(config_.sync);
    ap.sync->on_beacon(timing);
    ap.record.clock = ap.sync->state();
}

// A synced range from the clock state before this beacon updates it, so a
// WiFi position never contains its own beacon twice.
void WifiChain::remember_range(const hal::MacAddress& bssid, DeviceState& dev, const BeaconTiming& timing,
                               bool common_clock) {
    if (!located_for_use(bssid) || timing.t_rx_sigma_ns > config_.max_locating_sigma_ns) return;
    std::optional<ApRangeInput> range = held_utc_range(bssid, timing);
    const ApState& ap = aps_.at(bssid);
    const ApRecord& rec = ap.record;
    if (!range && ap.sync) {
        if (auto state = ap.sync->state(); state && !state->includes_propagation) {
            range = synced_range(timing, *state, config_.sync.noise, rec.location.ap_enu_m,
                                 rec.location.cov_enu_m2);
        }
    }
    if (!range && rec.location.pseudorange_count > 0) range = synced_range(timing, rec.location);
    if (!range) return;
    const hal::UtcTime t = timing.t_rx_utc;
    std::erase_if(dev.recent, [&](const RecentRange& r) {
        return hal::seconds_between(r.t_utc, t) > config_.position_window_s;
    });
    if (dev.recent.size() >= kMaxRecentRanges) dev.recent.pop_front();
    dev.recent.push_back({bssid, t, *range, common_clock});
}

WifiOutput WifiChain::on_beacon(const hal::WifiBeacon& beacon, const std::optional<ClockMapping>& mapping,
                                const std::optional<LocalFrame>& frame) {
    ++counters_.beacons;
    ApRecord& rec = record_of(beacon);
    WifiOutput out;
    if (!config_.enabled) return out;
    if (frame) apply_loads(*frame);
    bool common_clock = true;
    const auto timing = mapping ? receive_timing(beacon, *mapping, common_clock) : std::nullopt;
    if (!timing || !frame) {
        ++counters_.beacons_unmapped;
        return out;
    }
    out.used = true;
    rec.last_heard_utc = timing->t_rx_utc;
    DeviceState& dev = devices_[beacon.device];
    remember_range(beacon.bssid, dev, *timing, common_clock);
    update_sync(beacon.bssid, dev, *timing);
    touch(rec);
    if (timing->t_rx_sigma_ns > config_.max_locating_sigma_ns) {
        ++counters_.too_coarse;
    } else {
        if (dev.waiting.size() >= kMaxWaiting) {
            dev.waiting.pop_front();
            ++counters_.unpaired;
        }
        dev.waiting.push_back({beacon.bssid, *timing});
    }
    out.fix = try_position(beacon.device, dev, *frame, beacon.t_rx, timing->t_rx_utc);
    return out;
}

}  // namespace seampos::engine
