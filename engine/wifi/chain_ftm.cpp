// WifiChain, FTM: 802.11mc ranges → per-AP FTM locator at the device's
// GNSS positions → AP record; FTM ranges to located APs → WiFi fixes.
// docs/wifi-ftm-engine.md.
#include <algorithm>
#include <cmath>
#include <limits>
#include <set>

#include "engine/wifi/chain.hpp"

namespace seampos::engine {

namespace {

constexpr std::size_t kMaxWaitingRanges = 4096;
constexpr double kMinRangeVarM2 = 0.1 * 0.1;  // a reported spread of 0 is not certainty
constexpr double kMinRangeM = -5.0;           // FTM may report slightly negative ranges
constexpr double kDropOutS = 2.0;             // an AP unheard this long is not waited for

// The FTM solution as an ApSolution: position and covariance; no clock
// (b0, b1, t0 zero), no pseudoranges (pseudorange_count 0 marks it FTM).
ApSolution as_ap_solution(const FtmApSolution& s) {
    ApSolution a;
    a.valid = true;
    a.ap_enu_m = s.ap_enu_m;
    a.cov_enu_m2 = s.cov_enu_m2;
    a.cov_state.topLeftCorner<2, 2>() = s.cov_enu_m2.topLeftCorner<2, 2>();
    a.hdop = s.hdop;
    a.residual_rms_m = s.residual_rms_m;
    a.reference_count = s.reference_count;
    a.outlier_count = s.outlier_count;
    a.iterations = s.iterations;
    a.converged = s.converged;
    a.cost = s.cost;
    a.cross_spread_m = s.cross_spread_m;
    return a;
}

}  // namespace

const FtmLocator* WifiChain::ftm_locator(const hal::MacAddress& bssid) const {
    const ApState* ap = find_ap(bssid);
    return ap != nullptr && ap->ftm_locator ? &*ap->ftm_locator : nullptr;
}

WifiOutput WifiChain::on_range(const hal::WifiRange& range, const std::optional<ClockMapping>& mapping) {
    ++counters_.ranges;
    ApRecord& rec = ap_state(range.bssid).record;
    WifiOutput out;
    if (!config_.enabled || !config_.ftm.enabled) return out;
    const WifiFtmConfig& fc = config_.ftm;
    const bool plausible = std::isfinite(range.range_m) && std::isfinite(range.range_var_m2) &&
                           range.range_var_m2 >= 0.0 && range.range_m >= kMinRangeM &&
                           range.range_m <= fc.max_range_m && std::sqrt(range.range_var_m2) <= fc.max_range_sigma_m;
    if (!mapping || !plausible) {
        ++ftm_counters_.rejected;
        return out;
    }
    ++ftm_counters_.ranges_used;
    out.used = true;
    const hal::UtcTime t_utc = mapping->to_utc(range.t);
    const FtmRange r{range.bssid, range.t, t_utc, range.range_m, std::max(range.range_var_m2, kMinRangeVarM2)};
    rec.last_heard_utc = t_utc;
    FtmDeviceState& st = devices_[range.device].ftm;
    st.heard = true;
    if (st.waiting.size() >= kMaxWaitingRanges) {
        st.waiting.pop_front();
        ++ftm_counters_.unpaired;
    }
    st.waiting.push_back(r);
    std::erase_if(st.recent, [&](const FtmRange& x) {
        return x.bssid == r.bssid || hal::seconds_between(x.t_utc, r.t_utc) > kDropOutS;
    });
    st.recent.push_back(r);
    out.fix = ftm_position(range.device, r);
    return out;
}

// The receiver position at the range, interpolated between the fixes around
// it; the nearer fix is the reference (one per device and fix epoch: its
// error is common to every range taken in its interval).
void WifiChain::ftm_pair(const std::string& device, const FtmRange& r, const TimedFix& before,
                         const TimedFix& after) {
    const double span = hal::seconds_between(before.t_utc, after.t_utc);
    const double alpha =
        span > 0.0 ? std::clamp(hal::seconds_between(before.t_utc, r.t_utc) / span, 0.0, 1.0) : 1.0;
    const Eigen::Vector3d at = before.enu_m + alpha * (after.enu_m - before.enu_m);
    const TimedFix& ref = alpha < 0.5 ? before : after;
    FtmObservation obs{device, r.t_utc, r.range_m, r.var_m2, ref.enu_m, ref.cov_enu_m2, ref.t_utc, at - ref.enu_m};
    ApState& ap = ap_state(r.bssid);
    if (!ap.ftm_locator) ap.ftm_locator.emplace(config_.ftm.locator);
    ap.ftm_locator->add(obs);
    ApRecord& rec = ap.record;
    ++rec.observations;
    if (std::find(rec.devices.begin(), rec.devices.end(), device) == rec.devices.end()) {
        rec.devices.insert(std::lower_bound(rec.devices.begin(), rec.devices.end(), device), device);
    }
    ++ftm_counters_.paired;
}

// Called at the end of on_gnss_fix (the fix is already dev.fixes.back()).
void WifiChain::ftm_on_gnss_fix(const std::string& device, const LocalFrame& frame) {
    if (!config_.enabled || !config_.ftm.enabled) return;
    if (!ftm_frame_) ftm_frame_ = frame;
    const auto dit = devices_.find(device);
    if (dit == devices_.end() || dit->second.fixes.empty() || !dit->second.ftm.heard) return;
    const auto& fixes = dit->second.fixes;
    FtmDeviceState& st = dit->second.ftm;
    const TimedFix& now = fixes.back();
    const TimedFix* before = fixes.size() >= 2 ? &fixes.front() : nullptr;
    const bool good = before != nullptr && horizontal_sigma_m(now.cov_enu_m2) <= config_.max_reference_sigma_m &&
                      horizontal_sigma_m(before->cov_enu_m2) <= config_.max_reference_sigma_m &&
                      hal::seconds_between(before->t_utc, now.t_utc) <= config_.max_fix_gap_s;
    std::set<hal::MacAddress> changed;
    std::deque<FtmRange> later;
    for (const FtmRange& r : st.waiting) {
        if (r.t_utc >= now.t_utc) {
            later.push_back(r);
        } else if (good && r.t_utc >= before->t_utc) {
            ftm_pair(device, r, *before, now);
            changed.insert(r.bssid);
        } else {
            ++ftm_counters_.unpaired;  // kept in `recent`: positioning only
        }
    }
    st.waiting = std::move(later);
    for (const auto& bssid : changed) {
        ApState& ap = aps_.at(bssid);
        const FtmApSolution& s = ap.ftm_locator->solve_pending();
        if (!s.valid) continue;
        ApRecord& rec = ap.record;
        if (!rec.ftm || rec.ftm->cost != s.cost || rec.ftm->range_count != s.range_count) {
            rec.ftm = s;
            ftm_counters_.outliers += s.outlier_count;
            touch(rec);
        }
    }
    for (auto& [bssid, ap] : aps_) {
        if (ap.ftm_locator) ftm_publish(ap);
    }
}

// Which estimate the record's location holds: the FTM position when it is
// located and the beacon-TOA one is absent or worse by horizontal σ.
void WifiChain::ftm_publish(ApState& ap) {
    ApRecord& rec = ap.record;
    // The TOA path (solve_changed, the tracker) writes `location` without
    // knowing of FTM: a location with pseudoranges, or a stored one, is not ours.
    if (rec.location_source == ApLocationSource::Ftm && (rec.location.pseudorange_count > 0 || rec.loaded)) {
        rec.location_source = ApLocationSource::BeaconToa;
    }
    const double inf = std::numeric_limits<double>::infinity();
    const ApLocator* toa = ap.locator ? &*ap.locator : nullptr;
    const bool toa_ok = toa != nullptr && toa->solution().pseudorange_count > 0 &&
                        counts_as_located(toa->solution(), config_);
    double toa_sigma = toa_ok ? horizontal_sigma_m(toa->solution().cov_enu_m2) : inf;
    if (rec.location_source == ApLocationSource::BeaconToa && rec.location.valid) {
        toa_sigma = horizontal_sigma_m(rec.location.cov_enu_m2);
    }
    // The TOA rule's geometry floor holds for ranges too: beside a straight
    // walk the linearised σ is not to be trusted.
    const bool ftm_ok = rec.ftm && rec.ftm->located && horizontal_sigma_m(rec.ftm->cov_enu_m2) <= config_.max_located_sigma_m &&
                        rec.ftm->cross_spread_m >= config_.min_located_cross_spread_m;
    const double ftm_sigma = ftm_ok ? horizontal_sigma_m(rec.ftm->cov_enu_m2) : inf;
    if (ftm_ok && ftm_sigma < toa_sigma) {
        const ApSolution a = as_ap_solution(*rec.ftm);
        if (rec.location_source != ApLocationSource::Ftm || a.ap_enu_m != rec.location.ap_enu_m ||
            a.cov_enu_m2 != rec.location.cov_enu_m2) {
            if (rec.location_source != ApLocationSource::Ftm) ++ftm_counters_.aps_located;
            rec.location = a;
            rec.location_source = ApLocationSource::Ftm;
            rec.loaded = false;
            touch(rec);
        }
    } else if (rec.location_source == ApLocationSource::Ftm && toa_ok && toa_sigma <= ftm_sigma) {
        rec.location = toa->solution();
        rec.location_source = ApLocationSource::BeaconToa;
        touch(rec);
    }
}

// FTM ranges of the current session to usable APs, the device's own bias for
// that AP subtracted (its σ folded in) when every AP has it; else raw ranges
// and a common device bias state. Empty while the session is still arriving
// (an AP heard in the last kDropOutS has no fresh range yet).
std::vector<ApRangeInput> WifiChain::ftm_inputs(const std::string& device, const FtmDeviceState& st,
                                                hal::UtcTime t_utc, bool& with_bias) const {
    std::vector<ApRangeInput> raw;
    std::vector<ApRangeInput> corrected;
    bool complete = true;
    for (const FtmRange& r : st.recent) {
        if (!located_for_use(r.bssid)) continue;
        if (hal::seconds_between(r.t_utc, t_utc) > config_.position_window_s) {
            complete = false;
            continue;
        }
        const ApRecord& rec = aps_.at(r.bssid).record;
        ApRangeInput in{rec.location.ap_enu_m, rec.location.cov_enu_m2, r.range_m, std::sqrt(r.var_m2)};
        raw.push_back(in);
        const auto bias = rec.ftm ? rec.ftm->bias_of(device) : std::nullopt;
        if (!bias) continue;
        in.range_m -= bias->first;
        in.range_sigma_m = std::sqrt(r.var_m2 + bias->second * bias->second);
        corrected.push_back(in);
    }
    const std::size_t need = config_.ftm.min_position_aps;
    if (!complete && raw.size() < need + 1) return {};
    with_bias = corrected.size() < raw.size();
    return with_bias ? raw : corrected;
}

// One WiFi fix per position_interval_s (the interval shared with the beacon
// fixes). When beacon-TOA ranges exist too, both are solved and the smaller
// horizontal σ is published.
std::optional<Fix> WifiChain::ftm_position(const std::string& device, const FtmRange& latest) {
    if (!ftm_frame_) return std::nullopt;
    DeviceState& dev = devices_[device];
    const hal::UtcTime t = latest.t_utc;
    if (dev.last_position_utc && hal::seconds_between(*dev.last_position_utc, t) < config_.position_interval_s) {
        return std::nullopt;
    }
    bool with_bias = false;
    const auto inputs = ftm_inputs(device, dev.ftm, t, with_bias);
    if (inputs.size() < config_.ftm.min_position_aps + (with_bias ? 1 : 0)) return std::nullopt;
    ++ftm_counters_.position_attempts;
    WifiPositionConfig pc = config_.position;
    pc.estimate_device_bias = with_bias;
    pc.device_up_m = dev.last_up_m;
    const WifiPositionSolution s = locate_device(inputs, pc, dev.last_en_m);
    if (!s.valid || !s.enu_m.allFinite()) return std::nullopt;
    std::optional<Fix> beacon;
    if (!dev.recent.empty()) beacon = try_position(device, dev, *ftm_frame_, latest.t_mono, t);
    dev.last_position_utc = t;
    if (beacon && horizontal_sigma_m(beacon->cov_enu_m2) < horizontal_sigma_m(s.cov_enu_m2)) return beacon;
    ++ftm_counters_.positions;
    ++counters_.positions;
    dev.last_en_m = s.enu_m.head<2>();
    return wifi_fix_of(s, device, latest.t_mono, t, *ftm_frame_);
}

}  // namespace seampos::engine
