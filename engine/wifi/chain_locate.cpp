// WifiChain, locating APs: this engine's GNSS fixes and peers' observations
// as reference positions, each AP's locator and tracker, the clock priors of
// UTC-synced APs, stored APs, and device positioning from located APs.
#include <algorithm>
#include <cmath>
#include <map>

#include <Eigen/Cholesky>

#include "engine/wifi/chain.hpp"

namespace seampos::engine {

namespace {

constexpr double kPeerSolveSpacingS = 1.0;  // peers' data alone solves at most this often

void add_device(std::vector<std::string>& devices, const std::string& id) {
    const auto it = std::lower_bound(devices.begin(), devices.end(), id);
    if (it == devices.end() || *it != id) devices.insert(it, id);
}

}  // namespace

// The receiver's position at the beacon, interpolated between the fixes
// around it; the nearer fix is its reference, the rest is a known offset.
ApObservation WifiChain::observation(const std::string& device, const WaitingBeacon& w,
                                     const TimedFix& before, const TimedFix& after) const {
    const hal::UtcTime t = w.timing.t_rx_utc;
    const double span = hal::seconds_between(before.t_utc, after.t_utc);
    const double alpha = span > 0.0 ? std::clamp(hal::seconds_between(before.t_utc, t) / span, 0.0, 1.0) : 1.0;
    const Eigen::Vector3d at = before.enu_m + alpha * (after.enu_m - before.enu_m);
    const TimedFix& ref = alpha < 0.5 ? before : after;
    ApObservation obs;
    obs.device = device;
    obs.t_rx_utc = w.timing.t_rx_utc;
    obs.t_rx_sigma_ns = w.timing.t_rx_sigma_ns;
    obs.t_tx_ap = w.timing.t_tx_ap;
    obs.tx_sigma_ns = w.timing.tx_sigma_ns.value_or(config_.sync.tx_sigma_ns);
    obs.rx_enu_m = ref.enu_m;
    obs.rx_cov_enu_m2 = ref.cov_enu_m2;
    obs.reference_utc = ref.t_utc;
    obs.rx_offset_m = at - ref.enu_m;
    return obs;
}

bool WifiChain::tracking(const hal::MacAddress& bssid) const {
    const ApState* ap = find_ap(bssid);
    return ap != nullptr && ap->tracker && !ap->tracker->lost();
}

// The locator keeps collecting (so a lost track can be re-solved at once);
// while a track holds, the tracker alone updates the record.
void WifiChain::locate(const hal::MacAddress& bssid, const ApObservation& obs) {
    ApState& ap = ap_state(bssid);
    if (!ap.locator) ap.locator.emplace(config_.locator);
    ApLocator& locator = *ap.locator;
    const std::uint64_t carries_dropped = locator.counters().clock_carries_dropped;
    if (locator.add_deferred(obs)) ap.pending_solve = obs.t_rx_utc;
    counters_.clock_carries_dropped += locator.counters().clock_carries_dropped - carries_dropped;
    ApRecord& rec = ap.record;
    ++rec.observations;
    add_device(rec.devices, obs.device);
    if (!tracking(bssid)) return;
    const TrackOutcome outcome = ap.tracker->update(obs);
    if (outcome == TrackOutcome::Updated) ++counters_.tracker_updates;
    if (outcome == TrackOutcome::Gated) ++counters_.tracker_gated;
    if (outcome == TrackOutcome::Lost) {
        ++counters_.tracks_lost;
        ap.tracker.reset();
        return;
    }
    rec.location = ap.tracker->solution();
    touch(rec);
}

bool counts_as_located(const ApSolution& s, const WifiChainConfig& config) {
    return s.valid && std::isfinite(s.hdop) && horizontal_sigma_m(s.cov_enu_m2) <= config.max_located_sigma_m &&
           s.rival_cost_gap >= config.min_rival_cost_gap &&
           (s.used_prior || s.cross_spread_m >= config.min_located_cross_spread_m);
}

bool location_contradicted(const ApSolution& latest, const ApSolution& located) {
    if (!latest.valid || !located.valid) return false;
    const Eigen::Vector2d d = (latest.ap_enu_m - located.ap_enu_m).head<2>();
    const Eigen::Matrix2d cov = latest.cov_enu_m2.topLeftCorner<2, 2>() + located.cov_enu_m2.topLeftCorner<2, 2>();
    if (!cov.allFinite()) return false;
    const auto ldlt = cov.ldlt();
    if (ldlt.info() != Eigen::Success) return false;
    return d.dot(ldlt.solve(d)) > kChi2TwoDof99;
}

void WifiChain::maybe_lock(const hal::MacAddress& bssid, const ApSolution& s, hal::UtcTime t) {
    if (!config_.track_after_lock || tracking(bssid) || !s.valid || !s.converged) return;
    const double sigma = horizontal_sigma_m(s.cov_enu_m2);
    const std::size_t min_refs = std::min(config_.lock_min_references, config_.locator.max_references);
    if (sigma > config_.lock_max_sigma_m || s.hdop > config_.lock_max_hdop ||
        s.pseudorange_count < config_.lock_min_pseudoranges || s.reference_count < min_refs ||
        s.cross_spread_m < config_.lock_min_cross_spread_m) {
        return;
    }
    ap_state(bssid).tracker.emplace(s, t, config_.tracker);
    ++counters_.locks;
}

// The AP clock's rate from engine/sync as a prior on waploc's drift b1 = c·rate;
// with the range unknown the rate also holds the walker's radial speed.
void WifiChain::apply_drift_prior(const hal::MacAddress& bssid, ApLocator& locator) const {
    const ApState* ap = find_ap(bssid);
    if (ap == nullptr || !ap->sync) return;
    const auto state = ap->sync->state();
    if (!state || state->updates_since_start < 2) return;
    const double b1 = state->rate_ppb * 1e-9 * kSpeedOfLightMps;
    double sigma = state->rate_sigma_ppb() * 1e-9 * kSpeedOfLightMps;
    const bool independent_range = !state->includes_propagation && ap->record.loaded;
    if (!independent_range) sigma = std::hypot(sigma, kWalkingRadialSpeedMps);
    locator.set_drift_prior(b1, sigma);
}

bool WifiChain::configured_synced(const hal::MacAddress& bssid) const {
    const auto& s = config_.synced_aps;
    if (s.offset_sigma_ns <= 0.0) return false;
    return s.bssids.empty() || std::find(s.bssids.begin(), s.bssids.end(), bssid) != s.bssids.end();
}

// A servo-held UTC clock (correlation_s > 0) is UTC to its σ at every
// moment, so a range needs no offset estimate: an AP from the map that this
// device never heard outdoors, or one heard only deep indoors long after its
// sync state went stale, still ranges to σ. A clock set once drifts from its
// setting unobserved, so it ranges through engine/sync or waploc's fit.
std::optional<ApRangeInput> WifiChain::held_utc_range(const hal::MacAddress& bssid, const BeaconTiming& timing) {
    const auto& s = config_.synced_aps;
    if (s.correlation_s <= 0.0 || !configured_synced(bssid)) return std::nullopt;
    ApRecord& rec = aps_.at(bssid).record;
    if (rec.synced_contradicted) return std::nullopt;
    const double rx_minus_tx_ns = static_cast<double>(hal::to_ns(timing.t_rx_utc) - hal::to_ns(timing.t_tx_ap));
    if (std::abs(rx_minus_tx_ns) > s.max_offset_ns) {
        rec.synced_contradicted = true;
        ++counters_.synced_contradicted;
        return std::nullopt;
    }
    ++counters_.utc_clock_ranges;
    ApRangeInput range = utc_clock_range(timing, s.offset_sigma_ns, rec.location.ap_enu_m, rec.location.cov_enu_m2);
    range.common_correlation_s = s.correlation_s;
    return range;
}

// A UTC-synced AP: its clock's offset and rate from UTC are known to the
// discipline's σ. The first T_rx − t_tx of a window holds that offset plus
// the propagation (microseconds at most), so a clock milliseconds or days off
// UTC is not synced, whatever the configuration says: it is counted and
// located as any other AP.
void WifiChain::apply_clock_priors(const hal::MacAddress& bssid, ApLocator& locator) {
    ApRecord& rec = ap_state(bssid).record;
    if (configured_synced(bssid) && !rec.synced_contradicted) {
        const auto anchor = locator.window_anchor_ns();
        const auto& s = config_.synced_aps;
        if (!anchor || std::abs(static_cast<double>(*anchor)) <= s.max_offset_ns) {
            locator.set_offset_prior(synced_offset_prior(bssid, locator));
            locator.set_drift_prior(0.0, s.rate_sigma_ppb * 1e-9 * kSpeedOfLightMps);
            return;
        }
        rec.synced_contradicted = true;
        ++counters_.synced_contradicted;
        locator.clear_offset_prior();
        locator.clear_drift_prior();
    }
    apply_drift_prior(bssid, locator);
}

// The configured prior; on a shared reference, combined with what the other
// APs' data say about the reference's offset (engine/shared_clock).
ApOffsetPrior WifiChain::synced_offset_prior(const hal::MacAddress& bssid, const ApLocator& locator) {
    const auto& s = config_.synced_aps;
    ApOffsetPrior base{0.0, s.offset_sigma_ns, s.correlation_s};
    if (!s.shared_reference || s.correlation_s > 0.0) return base;
    base.copy_interval_s = s.copy_interval_s;
    base.copy_sigma_ns = s.reference_sigma_ns;
    const auto t0 = locator.window_start();
    if (!t0) return base;
    std::vector<SharedClockMessage> others;
    for (const auto& [other, ap] : aps_) {
        if (ap.shared_clock && other != bssid && !ap.record.synced_contradicted) others.push_back(*ap.shared_clock);
    }
    // Each AP's departure from the reference: the copy's error, and on
    // re-copied clocks its wander since the last copy as well.
    const double departure_ns2 = s.copy_interval_s > 0.0 ? copy_departure_cov_ns2(base, config_.locator.clock, 0.0)
                                                         : s.reference_sigma_ns * s.reference_sigma_ns;
    const SharedClockModel model{std::sqrt(departure_ns2), config_.locator.clock};
    const SharedClockPrior combined = shared_clock_prior(base, *t0, others, model);
    counters_.shared_clock_rejected += combined.messages_rejected;
    return combined.prior;
}

// A window that took the set-once prior says what its data hold on the offset;
// a later window (which took none) leaves its first window's message standing.
void WifiChain::remember_shared_clock(const hal::MacAddress& bssid, const ApSolution& solution) {
    if (!config_.synced_aps.shared_reference || !solution.set_once_offset_prior) return;
    ap_state(bssid).shared_clock = shared_clock_message(solution);
}

void WifiChain::solve_changed() {
    for (auto& [bssid, ap] : aps_) {
        if (!ap.pending_solve) continue;
        const hal::UtcTime t = *ap.pending_solve;
        ap.pending_solve.reset();
        if (tracking(bssid)) continue;
        ApLocator& locator = *ap.locator;
        apply_clock_priors(bssid, locator);
        const ApSolution before = locator.solution();
        const ApSolution& after = locator.solve_pending();
        remember_shared_clock(bssid, after);
        ApRecord& rec = ap.record;
        // Singular reference geometry (HDOP +inf), a σ of kilometres, or a
        // mirror image the data cannot rule out is not a location yet: the
        // record keeps its clock and its previous location, as long as the
        // locator still agrees with it: beside a short walk a minimum right
        // next to the references has a small, meaningless σ, and more data
        // moves the locator elsewhere. (A stored entry is the locator's prior.)
        if (counts_as_located(after, config_)) {
            rec.location = after;
            rec.loaded = rec.loaded && after.pseudorange_count == 0;
            touch(rec);
            maybe_lock(bssid, after, t);
        } else if (!rec.loaded && location_contradicted(after, rec.location)) {
            rec.location = ApSolution{};
            ++counters_.locations_withdrawn;
            touch(rec);
        } else if (before.valid != after.valid) {
            touch(rec);
        }
    }
}

std::vector<PeerApObservation> WifiChain::on_gnss_fix(const Fix& fix, const LocalFrame& frame) {
    std::vector<PeerApObservation> shared;
    if (!config_.enabled || !fix.t_utc) return shared;
    apply_loads(frame);
    DeviceState& dev = devices_[fix.device];
    const TimedFix now{*fix.t_utc, fix.enu_m, fix.cov_enu_m2};
    dev.last_en_m = fix.enu_m.head<2>();
    dev.last_up_m = fix.enu_m.z();
    if (!dev.fixes.empty() && now.t_utc <= dev.fixes.back().t_utc) return shared;  // stale epoch
    const bool good = horizontal_sigma_m(now.cov_enu_m2) <= config_.max_reference_sigma_m;
    std::deque<WaitingBeacon> later;
    for (const auto& w : dev.waiting) {
        const hal::UtcTime t = w.timing.t_rx_utc;
        if (t >= now.t_utc) {
            later.push_back(w);  // heard after this epoch: belongs to the next interval
            continue;
        }
        const TimedFix* before = dev.fixes.empty() ? nullptr : &dev.fixes.back();
        const bool paired = before != nullptr && good && t >= before->t_utc &&
                            hal::seconds_between(before->t_utc, now.t_utc) <= config_.max_fix_gap_s &&
                            horizontal_sigma_m(before->cov_enu_m2) <= config_.max_reference_sigma_m;
        if (!paired) {
            ++counters_.unpaired;
            continue;
        }
        const ApObservation obs = observation(fix.device, w, *before, now);
        locate(w.bssid, obs);
        ++counters_.observations;
        if (config_.share_observations) {
            const Geodetic g = frame.to_geodetic(obs.rx_enu_m);
            shared.push_back({w.bssid, obs.t_rx_utc, obs.t_rx_sigma_ns, obs.t_tx_ap, obs.tx_sigma_ns,
                              g.lat_deg, g.lon_deg, g.h_m, obs.rx_cov_enu_m2,
                              *obs.reference_utc, obs.rx_offset_m});
        }
    }
    dev.waiting = std::move(later);
    dev.fixes.push_back(now);
    while (dev.fixes.size() > 2) dev.fixes.pop_front();
    solve_changed();
    ftm_on_gnss_fix(fix.device, frame);  // FTM ranges of this interval (engine/wifi/chain_ftm.cpp)
    return shared;
}

void WifiChain::on_peer_observation(const std::string& sender, const PeerApObservation& p,
                                    const LocalFrame& frame) {
    if (!config_.enabled) return;
    if (!std::isfinite(p.lat_deg) || !std::isfinite(p.lon_deg) || !p.cov_enu_m2.allFinite() ||
        !p.offset_enu_m.allFinite() || horizontal_sigma_m(p.cov_enu_m2) > config_.max_reference_sigma_m) {
        return;
    }
    ApObservation obs;
    obs.device = sender;
    obs.t_rx_utc = p.t_rx_utc;
    obs.t_rx_sigma_ns = p.t_rx_sigma_ns;
    obs.t_tx_ap = p.t_tx_ap;
    obs.tx_sigma_ns = p.tx_sigma_ns;
    obs.rx_enu_m = frame.to_enu({p.lat_deg, p.lon_deg, p.h_m});
    obs.rx_cov_enu_m2 = p.cov_enu_m2;
    obs.reference_utc = p.reference_utc;
    obs.rx_offset_m = p.offset_enu_m;
    locate(p.bssid, obs);
    ++counters_.peer_observations;
    // With fixes of our own, our next fix solves; without, peers' data solves
    // at most once a second of their time.
    const hal::UtcTime t = p.t_rx_utc;
    const bool own_fixes = std::any_of(devices_.begin(), devices_.end(), [&](const auto& d) {
        return !d.second.fixes.empty() &&
               std::abs(hal::seconds_between(d.second.fixes.back().t_utc, t)) <= config_.max_fix_gap_s;
    });
    if (!own_fixes && hal::seconds_between(last_peer_solve_, t) >= kPeerSolveSpacingS) {
        last_peer_solve_ = t;
        solve_changed();
    }
}

void WifiChain::load_ap(const StoredAp& stored) { pending_loads_.push_back(stored); }

void WifiChain::apply_loads(const LocalFrame& frame) {
    for (const StoredAp& s : pending_loads_) {
        if (!s.cov_enu_m2.allFinite() || !std::isfinite(s.lat_deg) || !std::isfinite(s.lon_deg)) continue;
        ApPositionPrior prior{frame.to_enu({s.lat_deg, s.lon_deg, s.h_m}), s.cov_enu_m2, false, {}, {}, {}};
        ApState& ap = ap_state(s.bssid);
        if (!ap.locator) ap.locator.emplace(config_.locator);
        ApLocator& locator = *ap.locator;
        locator.set_position_prior(prior);
        ApRecord& rec = ap.record;
        if (rec.ssid.empty()) rec.ssid = s.ssid;
        if (!rec.location.valid) {
            rec.location = locator.solution();
            rec.location.hdop = s.hdop;
            rec.location.reference_count = s.reference_count;
            rec.loaded = true;
        }
        touch(rec);
    }
    pending_loads_.clear();
}

// One WiFi position per position_interval_s from the latest synced range of
// every usable AP. The device clock bias is a state when the receive times
// went through the device's own clock and that clock is uncertain.
std::optional<Fix> WifiChain::try_position(const std::string& device, DeviceState& dev, const LocalFrame& frame,
                                           hal::MonoTime t_mono, hal::UtcTime t_utc) {
    if (dev.last_position_utc && hal::seconds_between(*dev.last_position_utc, t_utc) < config_.position_interval_s) {
        return std::nullopt;
    }
    // Each AP's beacons in the window, in arrival order (the newest last).
    std::map<hal::MacAddress, std::pair<std::vector<ApRangeInput>, std::vector<hal::UtcTime>>> by_ap;
    bool common = false;
    for (const auto& r : dev.recent) {
        if (hal::seconds_between(r.t_utc, t_utc) > config_.position_window_s) continue;
        auto& [window, times] = by_ap[r.bssid];
        window.push_back(r.range);
        times.push_back(r.t_utc);
        common = common || r.common_clock;
    }
    std::vector<ApRangeInput> ranges;
    for (const auto& [bssid, window] : by_ap) ranges.push_back(combine_window_ranges(window.first, window.second));
    WifiPositionConfig pc = config_.position;
    pc.estimate_device_bias = pc.estimate_device_bias || common;
    const std::size_t need = config_.min_position_aps + (pc.estimate_device_bias ? 1 : 0);
    if (ranges.size() < need) return std::nullopt;
    ++counters_.position_attempts;
    dev.last_position_utc = t_utc;
    pc.device_up_m = dev.last_up_m;
    const WifiPositionSolution s = locate_device(ranges, pc, dev.last_en_m);
    if (!s.valid || !s.enu_m.allFinite()) return std::nullopt;
    ++counters_.positions;
    dev.last_en_m = s.enu_m.head<2>();
    return wifi_fix_of(s, device, t_mono, t_utc, frame);
}

std::vector<ApRecord> WifiChain::changed_since(std::uint64_t revision) const {
    std::vector<ApRecord> out;
    for (const auto& [bssid, ap] : aps_) {
        if (ap.record.revision > revision) out.push_back(ap.record);
    }
    return out;
}

const ApLocator* WifiChain::locator(const hal::MacAddress& bssid) const {
    const ApState* ap = find_ap(bssid);
    return ap != nullptr && ap->locator ? &*ap->locator : nullptr;
}

const ApTracker* WifiChain::tracker(const hal::MacAddress& bssid) const {
    const ApState* ap = find_ap(bssid);
    return ap != nullptr && ap->tracker ? &*ap->tracker : nullptr;
}

const ApClockSync* WifiChain::sync(const hal::MacAddress& bssid) const {
    const ApState* ap = find_ap(bssid);
    return ap != nullptr && ap->sync ? &*ap->sync : nullptr;
}

}  // namespace seampos::engine
