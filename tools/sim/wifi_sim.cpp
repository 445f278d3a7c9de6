#include "tools/sim/wifi_sim.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <stdexcept>
#include <string>

#include "tools/sim/core_random.hpp"
#include "tools/sim/wifi_ftm.hpp"
#include "tools/sim/scenario.hpp"
#include "drivers/common/pcap_writer.hpp"
#include "hal/units.hpp"

namespace seampos::sim {

namespace {

using hal::kSpeedOfLightMps;
// 802.11b DCF (IEEE 802.11-2020 Table 16-4, DSSS PHY): DIFS = SIFS + 2 slots.
constexpr std::int64_t kDifsNs = 50'000;
constexpr std::int64_t kSlotNs = 20'000;
constexpr int kCwMin = 31;
// Time past the scenario's end that AP clocks are generated for (propagation, backoff).
constexpr std::int64_t kClockMarginNs = 1'000'000'000;

int ap_freq_mhz(const WifiSpec& spec, const ApSpec& ap, std::size_t index) {
    if (const auto it = spec.channel_freq_mhz.find(ap.channel); it != spec.channel_freq_mhz.end()) {
        return static_cast<int>(std::lround(it->second));
    }
    const int f = standard_channel_freq_mhz(ap.channel);
    if (f == 0) {
        throw ScenarioError("aps[" + std::to_string(index) + "]: channel " + std::to_string(ap.channel) +
                            " has no standard frequency; give it in [wifi.channel_freq_mhz]");
    }
    return f;
}

// The TBTT schedule in the AP's own clock: TSF = k * interval, each beacon sent
// after its channel access delay; stops at the scenario's end.
std::vector<BeaconTx> beacon_schedule(const SimAp& ap, const WifiSpec& spec, std::int64_t duration_ns, Rng& rng) {
    const std::int64_t interval_ns = static_cast<std::int64_t>(ap.spec.beacon_interval_tu) * 1024 * 1000;
    std::int64_t k = (ap.clock.start_ns() + interval_ns - 1) / interval_ns;  // first TBTT at or after t = 0
    auto sequence = static_cast<std::uint16_t>(rng() & 0x0FFF);
    std::vector<BeaconTx> out;
    for (;; ++k) {
        std::int64_t t = ap.clock.true_from_clock_ns(k * interval_ns);
        if (spec.channel_access) t += kDifsNs + static_cast<std::int64_t>(rng() % (kCwMin + 1)) * kSlotNs;
        if (t > duration_ns) break;
        if (t < 0) continue;
        out.push_back({t, ap.clock.read_ns(t), sequence});
        sequence = static_cast<std::uint16_t>((sequence + 1) & 0x0FFF);
    }
    return out;
}

std::int8_t to_dbm_byte(double dbm) {
    return static_cast<std::int8_t>(std::clamp<long>(std::lround(dbm), -128, 127));
}

}  // namespace

WifiSimulator::WifiSimulator(const World& world, ErrorModel model) : world_(world), model_(model) {
    const auto& scenario = world_.scenario();
    const WifiSpec& spec = scenario.wifi;
    if (follows_reference_clock(spec)) {
        // On the grid of a 100 TU beacon interval, the APs' own step in the thesis's scenarios.
        Rng rng = make_rng(world_.seed(), "apreference", 0);
        reference_.emplace(spec.ap_sync_sigma_ns, spec.clock_noise, 100 * 1024e-6,
                           world_.duration_ns() + kClockMarginNs, rng);
    }
    aps_.reserve(scenario.aps.size());
    for (std::size_t i = 0; i < scenario.aps.size(); ++i) aps_.push_back(make_ap(i));
}

SimAp WifiSimulator::make_ap(std::size_t index) const {
    const WifiSpec& spec = world_.scenario().wifi;
    const ApSpec& ap = world_.scenario().aps[index];
    if (ap.beacon_interval_tu < 1 || ap.beacon_interval_tu > 65535) {
        throw ScenarioError("aps[" + std::to_string(index) + "]: beacon_interval_tu out of range [1, 65535]");
    }
    MacAddress bssid{};
    try {
        bssid = parse_mac(ap.bssid);
    } catch (const std::invalid_argument& e) {
        throw ScenarioError("aps[" + std::to_string(index) + "]: bssid: " + e.what());
    }
    if (ap.ssid.size() > 32 || ap.ssid.find_first_of(",\n\r\"") != std::string::npos) {
        throw ScenarioError("aps[" + std::to_string(index) + "]: ssid: at most 32 bytes, without commas, quotes or line ends");
    }
    Rng rng = make_rng(world_.seed(), "apclock", index);
    // The TSF counts from the AP's power-up: any time in the last tsf_start_max_s.
    auto tsf_start_us = static_cast<std::int64_t>(uniform01(rng) * spec.tsf_start_max_s * 1e6);
    const double step_s = ap.beacon_interval_tu * 1024e-6;
    const std::int64_t span_ns = world_.duration_ns() + kClockMarginNs;
    const bool synced = spec.ap_clock == "synced";
    // A synced AP's clock (and so its TSF) reads UTC.
    if (synced) tsf_start_us = world_.utc_ns(0) / 1000;
    ApClock clock = synced ? ApClock::synced(world_.utc_ns(0), spec.ap_resync_s, spec.ap_sync_sigma_ns,
                                             spec.clock_noise, step_s, span_ns, rng,
                                             reference_ ? &*reference_ : nullptr)
                           : ApClock(ap.clock_offset_ppm, tsf_start_us * 1000, spec.clock_noise, step_s, span_ns, rng);
    SimAp out{ap, bssid, ap_freq_mhz(spec, ap, index), tsf_start_us, std::move(clock), {}};
    Rng access = make_rng(world_.seed(), "apbeacon", index);
    out.beacons = beacon_schedule(out, spec, world_.duration_ns(), access);
    return out;
}

BeaconFields WifiSimulator::beacon_fields(std::size_t a, std::size_t b) const {
    const SimAp& ap = aps_.at(a);
    const BeaconTx& tx = ap.beacons.at(b);
    BeaconFields f;
    f.bssid = ap.bssid;
    f.ssid = ap.spec.ssid;
    f.channel = static_cast<std::uint8_t>(ap.spec.channel);
    f.five_ghz = ap.freq_mhz >= 3000;
    f.sequence = tx.sequence;
    f.tsf_us = static_cast<std::uint64_t>(tx.ap_tx_ns / 1000);
    f.beacon_interval_tu = static_cast<std::uint16_t>(ap.spec.beacon_interval_tu);
    // No shipping AP sends a nanosecond transmit time: only the thesis's model has it.
    if (model_ == ErrorModel::Thesis) f.tx_time_ns = tx.ap_tx_ns;
    return f;
}

// Propagation, reception and the receiver's timestamps of one beacon at one
// device. Always draws three normals so the stream stays aligned whether or not
// the beacon is heard.
bool WifiSimulator::receive_one(std::size_t device, std::size_t a, std::size_t b, Rng& rng, BeaconRx& out) const {
    const WifiSpec& spec = world_.scenario().wifi;
    const SimAp& ap = aps_[a];
    const BeaconTx& tx = ap.beacons[b];
    const double shadow_db = spec.rssi_sigma_db * standard_normal(rng);
    const double time_error = standard_normal(rng);
    const double latency_ns = std::abs(standard_normal(rng)) * spec.host_latency_us * 1e3;

    const DeviceState st = world_.state(device, tx.t_tx_ns);
    const double rssi_dbm = ap.spec.tx_power_dbm -
                            world_.path_loss_db(ap.spec.position_m, st.position_m, ap.freq_mhz) + shadow_db;
    if (rssi_dbm < spec.sensitivity_dbm) return false;
    const double range_m = (ap.spec.position_m - st.position_m).norm();
    const double t_rx_ns = static_cast<double>(tx.t_tx_ns) + range_m / kSpeedOfLightMps * 1e9;
    const auto t_rx = static_cast<std::int64_t>(std::llround(t_rx_ns));

    RadiotapFields& r = out.radiotap;
    r.channel_freq_mhz = static_cast<std::uint16_t>(ap.freq_mhz);
    r.channel_flags = channel_flags_for(ap.freq_mhz);
    r.rate_500kbps = beacon_rate_500kbps(ap.freq_mhz);
    r.dbm_antsignal = to_dbm_byte(rssi_dbm);
    r.tsft_us = static_cast<std::uint64_t>(world_.mono_ns(device, t_rx) / 1000);
    if (model_ == ErrorModel::Thesis) {
        // GNSS-disciplined (or network-synced) nanosecond receive time, UTC ns.
        const double sigma_ns = spec.time_reference == "network" ? spec.network_time_sigma_ns : spec.gnss_time_sigma_ns;
        // UTC ns (~1.4e18) is beyond a double's ns resolution: add the error to the true-time part only.
        r.timestamp = static_cast<std::uint64_t>(world_.utc_ns(std::llround(t_rx_ns + sigma_ns * time_error)));
        r.timestamp_accuracy = static_cast<std::uint16_t>(std::min(65535L, std::lround(sigma_ns)));
        r.timestamp_unit_pos = kTimestampUnitNs;
    } else {
        // iwlwifi's declared accuracy: 22 us for CCK (2.4 GHz beacons), 8 us for OFDM.
        const int accuracy_us = ap.freq_mhz < 3000 ? 22 : 8;
        const double t_mono = static_cast<double>(world_.mono_ns(device, t_rx)) + accuracy_us * 1e3 * time_error;
        r.timestamp = static_cast<std::uint64_t>(std::max(0.0, std::floor(t_mono / 1e3)));
        r.timestamp_accuracy = static_cast<std::uint16_t>(accuracy_us);
        r.timestamp_unit_pos = kTimestampUnitUs;
    }
    out.ap = a;
    out.beacon = b;
    out.pcap_ns = t_rx;  // true time of the MPDU's first bit; mapped to mono by the caller
    out.pcap_ns += std::llround(latency_ns);
    return true;
}

std::vector<BeaconRx> WifiSimulator::receive(std::size_t device) const {
    std::vector<BeaconRx> out;
    for (std::size_t a = 0; a < aps_.size(); ++a) {
        const SimAp& ap = aps_[a];
        Rng rng = make_rng(world_.seed(), "wifi-rx", (static_cast<std::uint64_t>(device) << 16) | a);
        if (ap.beacons.empty()) continue;
        // The host sees a frame after its last bit: MPDU bits at the beacon rate.
        const double mpdu_bits = 8.0 * static_cast<double>(encode_beacon(beacon_fields(a, 0)).size());
        const double rate_mbps = beacon_rate_500kbps(ap.freq_mhz) / 2.0;
        const auto airtime_ns = static_cast<std::int64_t>(std::llround(mpdu_bits / rate_mbps * 1e3));
        for (std::size_t b = 0; b < ap.beacons.size(); ++b) {
            BeaconRx rx;
            if (!receive_one(device, a, b, rng, rx)) continue;
            const std::int64_t t_host = rx.pcap_ns + airtime_ns;
            if (t_host > world_.duration_ns()) continue;  // the recording has ended
            rx.pcap_ns = world_.mono_ns(device, t_host);
            out.push_back(rx);
        }
    }
    std::stable_sort(out.begin(), out.end(), [](const BeaconRx& x, const BeaconRx& y) {
        return x.pcap_ns != y.pcap_ns ? x.pcap_ns < y.pcap_ns : x.ap < y.ap;
    });
    return out;
}

std::vector<StreamWritten> WifiSimulator::write_device(std::size_t device, const std::filesystem::path& device_dir) {
    if (!world_.scenario().wifi.enabled || !world_.device(device).has_wifi) return {};
    const std::vector<BeaconRx> rx = receive(device);
    drivers::PcapFileWriter pcap(device_dir / "wifi.pcap", drivers::kLinktypeRadiotap);
    for (const BeaconRx& r : rx) pcap.write(r.pcap_ns, encode_frame(r.radiotap, beacon_fields(r.ap, r.beacon)));
    const std::uint64_t records = pcap.records();
    const std::uint64_t bytes = pcap.close();
    std::vector<StreamWritten> out{StreamWritten{"wifi.pcap", records, bytes}};
    for (auto& w : FtmSimulator(world_, aps_).write_device(device, device_dir)) out.push_back(std::move(w));
    return out;
}

StreamWritten WifiSimulator::write_aps_csv(const std::filesystem::path& file) const {
    std::string text =
        "bssid,ssid,east_m,north_m,up_m,channel,freq_mhz,tx_power_dbm,beacon_interval_tu,"
        "clock_offset_ppm,tsf_start_us\n";
    for (const SimAp& ap : aps_) {
        char row[256];
        std::snprintf(row, sizeof row, ",%.3f,%.3f,%.3f,%d,%d,%.1f,%d,%.6g,%lld\n", ap.spec.position_m.x(),
                      ap.spec.position_m.y(), ap.spec.position_m.z(), ap.spec.channel, ap.freq_mhz,
                      ap.spec.tx_power_dbm, ap.spec.beacon_interval_tu, ap.clock.offset_ppm(),
                      static_cast<long long>(ap.tsf_start_us));
        text += ap.spec.bssid + "," + ap.spec.ssid + row;
    }
    std::ofstream out(file, std::ios::binary | std::ios::trunc);
    out << text;
    out.close();
    if (!out) throw std::runtime_error(file.string() + ": cannot write");
    return {"aps.csv", aps_.size(), text.size()};
}

}  // namespace seampos::sim
