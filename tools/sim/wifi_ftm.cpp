#include "tools/sim/wifi_ftm.hpp"

#include <algorithm>
#include <cmath>
#include <tuple>

#include "drivers/wifi/nl80211_pcap.hpp"
#include "tools/sim/core_random.hpp"

namespace seampos::sim {

namespace nl = drivers::wifi::nl80211;

namespace {

// Index of a (device, AP) pair's stream; 0xFFFF (no AP has it) is the device's
// own stream for the session phase.
std::uint64_t pair_index(std::size_t device, std::size_t ap) {
    return (static_cast<std::uint64_t>(device) << 16) | static_cast<std::uint64_t>(ap);
}
constexpr std::uint64_t kPhaseIndex = 0xFFFF;

// Mean NLOS excess of the path: the walls it crosses, each adding its mean.
double nlos_mean_m(const World& world, const WifiSpec& spec, const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
    const WallCount walls = world.walls_between(a.head<2>(), b.head<2>());
    return walls.thin * spec.ftm_nlos_thin_m + walls.thick * spec.ftm_nlos_thick_m;
}

// RTT in ps for a one-way range, as a driver reports it (2 r / c).
std::int64_t rtt_ps_for(double range_m) {
    return std::llround(2.0 * range_m / nl::kSpeedOfLightMps * 1e12);
}

}  // namespace

// A (session, AP) pair the device heard when the session started, with the
// draws of its result. Every session draws the same four numbers per pair
// whether or not the AP is heard, so the streams stay aligned.
struct FtmSimulator::Candidate {
    std::int64_t t_start_ns = 0;
    std::size_t ap = 0;
    double rssi_dbm = 0.0;
    double noise_sd = 0.0;  // standard normal
    double nlos_u = 0.0;    // uniform [0, 1): exponential NLOS excess by inversion
};

double FtmSimulator::bias_m(std::size_t device, std::size_t ap) const {
    const WifiSpec& spec = world_.scenario().wifi;
    Rng rng = make_rng(world_.seed(), "wifi-ftm", pair_index(device, ap));
    return uniform(rng, spec.ftm_bias_min_m, spec.ftm_bias_max_m);
}

std::vector<FtmSimulator::Candidate> FtmSimulator::candidates(std::size_t device) const {
    const WifiSpec& spec = world_.scenario().wifi;
    const auto interval_ns = static_cast<std::int64_t>(std::llround(spec.ftm_interval_s * 1e9));
    Rng phase_rng = make_rng(world_.seed(), "wifi-ftm", pair_index(device, kPhaseIndex));
    const auto phase_ns = static_cast<std::int64_t>(uniform01(phase_rng) * static_cast<double>(interval_ns));
    std::vector<Candidate> out;
    for (std::size_t a = 0; a < aps_.size(); ++a) {
        const SimAp& ap = aps_[a];
        if (!ap.spec.ftm_responder) continue;
        Rng rng = make_rng(world_.seed(), "wifi-ftm", pair_index(device, a));
        (void)uniform01(rng);  // the pair's bias (bias_m draws it again)
        for (std::int64_t t = phase_ns; t + kFtmPeerDurationNs <= world_.duration_ns(); t += interval_ns) {
            Candidate c{t, a, 0.0, 0.0, 0.0};
            const double shadow_db = spec.rssi_sigma_db * standard_normal(rng);
            c.noise_sd = standard_normal(rng);
            c.nlos_u = uniform01(rng);
            const Eigen::Vector3d p = world_.state(device, t).position_m;
            c.rssi_dbm = ap.spec.tx_power_dbm - world_.path_loss_db(ap.spec.position_m, p, ap.freq_mhz) + shadow_db;
            if (c.rssi_dbm >= spec.sensitivity_dbm) out.push_back(c);
        }
    }
    // Sessions in time order; within a session the peers in AP order (the request's order).
    std::stable_sort(out.begin(), out.end(), [](const Candidate& x, const Candidate& y) {
        return std::tie(x.t_start_ns, x.ap) < std::tie(y.t_start_ns, y.ap);
    });
    return out;
}

void FtmSimulator::finish(std::size_t device, const Candidate& c, std::int64_t t_true_ns, FtmRx& out) const {
    const WifiSpec& spec = world_.scenario().wifi;
    const SimAp& ap = aps_[c.ap];
    const Eigen::Vector3d p = world_.state(device, t_true_ns).position_m;
    out.t_true_ns = t_true_ns;
    out.pcap_ns = world_.mono_ns(device, t_true_ns);
    out.ap = c.ap;
    out.true_range_m = (ap.spec.position_m - p).norm();
    out.bias_m = bias_m(device, c.ap);
    out.nlos_m = -nlos_mean_m(world_, spec, ap.spec.position_m, p) * std::log1p(-c.nlos_u);
    out.noise_m = spec.ftm_sigma_m * c.noise_sd;
    out.rtt_ps = rtt_ps_for(out.true_range_m + out.bias_m + out.nlos_m + out.noise_m);
    out.reported_range_m = static_cast<double>(out.rtt_ps) * 1e-12 * nl::kSpeedOfLightMps / 2.0;
    out.rssi_dbm = c.rssi_dbm;
    out.frames_successful = kFtmFramesPerBurst - 1;  // the dataset's typical 7 of 8
}

std::vector<FtmRx> FtmSimulator::ranges(std::size_t device) const {
    std::vector<FtmRx> out;
    const std::vector<Candidate> cands = candidates(device);
    std::uint64_t cookie = 0;
    std::int64_t session = -1;
    int peer = 0;
    for (const Candidate& c : cands) {
        if (c.t_start_ns != session) {
            session = c.t_start_ns;
            peer = 0;
            ++cookie;
        }
        const std::int64_t t = c.t_start_ns + (++peer) * kFtmPeerDurationNs;
        if (t > world_.duration_ns()) continue;  // the recording has ended
        FtmRx rx;
        finish(device, c, t, rx);
        rx.cookie = cookie;
        out.push_back(rx);
    }
    std::stable_sort(out.begin(), out.end(), [](const FtmRx& x, const FtmRx& y) { return x.pcap_ns < y.pcap_ns; });
    return out;
}

namespace {

// The kernel's message for one peer: iwlwifi-like, RTT (ps) and its variance
// only, no distance; one burst of kFtmFramesPerBurst frames.
nl::NlMsg result_message(const FtmRx& rx, const SimAp& ap, double sigma_m) {
    nl::FtmResult f;
    f.burst_index = 0;
    f.num_ftmr_attempts = kFtmFramesPerBurst;
    f.num_ftmr_successes = static_cast<std::uint32_t>(rx.frames_successful);
    f.num_bursts_exp = 0;
    f.ftms_per_burst = kFtmFramesPerBurst;
    f.rssi_avg_half_dbm = static_cast<std::int32_t>(std::lround(rx.rssi_dbm * 2.0));
    f.rtt_avg_ps = rx.rtt_ps;
    const double sigma_ps = 2.0 * sigma_m / nl::kSpeedOfLightMps * 1e12;
    f.rtt_variance_ps2 = static_cast<std::uint64_t>(std::llround(sigma_ps * sigma_ps));
    nl::PmsrPeerResult peer;
    peer.addr = ap.bssid;
    peer.status = NL80211_PMSR_STATUS_SUCCESS;
    peer.host_time_boottime_ns = static_cast<std::uint64_t>(rx.pcap_ns);  // no suspend: BOOTTIME = MONOTONIC
    peer.final = true;
    peer.ftm = f;
    nl::PmsrResult r;
    r.wiphy = 0;
    r.wdev = 1;  // (wiphy 0 << 32) | first wdev
    r.cookie = rx.cookie;
    r.peers.push_back(peer);
    return nl::build_pmsr_result(kSimNl80211Family, r);
}

}  // namespace

std::vector<StreamWritten> FtmSimulator::write_device(std::size_t device, const std::filesystem::path& device_dir) const {
    const Scenario& s = world_.scenario();
    if (!s.wifi.enabled || !s.wifi.ftm || !world_.device(device).has_wifi) return {};
    const std::vector<FtmRx> rx = ranges(device);
    drivers::PcapFileWriter pcap(device_dir / "ftm.pcap", nl::kLinktypeNetlink);
    // The family record first, so readers learn which id is nl80211.
    const nl::NlMsg family = nl::build_family_announcement(kSimNl80211Family);
    pcap.write(world_.mono_ns(device, 0), nl::ftm_pcap_packet(nl::message_bytes(family.get())));
    for (const FtmRx& r : rx) {
        const nl::NlMsg msg = result_message(r, aps_[r.ap], s.wifi.ftm_sigma_m);
        pcap.write(r.pcap_ns, nl::ftm_pcap_packet(nl::message_bytes(msg.get())));
    }
    const std::uint64_t records = pcap.records();
    const std::uint64_t bytes = pcap.close();
    return {StreamWritten{"ftm.pcap", records, bytes}};
}

}  // namespace seampos::sim
