// Simulated 802.11mc Fine Timing Measurement: every device with WiFi runs one FTM
// session per `ftm_interval_s` with every FTM-responder AP it hears, and each
// peer result is written to the device's ftm.pcap as the kernel's
// NL80211_CMD_PEER_MEASUREMENT_RESULT message (drivers/wifi/nl80211_msg.hpp
// builds it; the same bytes the parser and the replay read). The range error
// model (docs/sim-wifi.md "FTM"): true range + a constant per (device, AP) bias
// + white noise + a positive NLOS excess per wall crossed. Draws come from the
// "wifi-ftm" stream, one per (device, AP) pair, so adding an AP or a device does
// not change the other pairs' numbers.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <vector>

#include "tools/sim/source_sim.hpp"
#include "tools/sim/wifi_sim.hpp"

namespace seampos::sim {

// The nl80211 generic-netlink family id the simulator's messages carry (the
// kernel assigns it at boot; ftm.pcap announces it in its first record).
inline constexpr int kSimNl80211Family = 0x21;
// One peer's FTM exchange plus its report takes this long after the session
// starts; peers of a session are ranged one after another.
inline constexpr std::int64_t kFtmPeerDurationNs = 25'000'000;
// FTM frames per burst, as Android's RTT API requests (the dataset: 8 attempted).
inline constexpr int kFtmFramesPerBurst = 8;

// One simulated peer result, with the truth behind it.
struct FtmRx {
    std::int64_t pcap_ns = 0;       // device CLOCK_MONOTONIC when the result reached the host
    std::int64_t t_true_ns = 0;     // true time of the same instant
    std::size_t ap = 0;
    std::uint64_t cookie = 0;       // the session's (one per device and interval)
    double true_range_m = 0.0;      // device-AP distance at t_true_ns (3D)
    double bias_m = 0.0;            // the pair's constant bias
    double nlos_m = 0.0;            // this result's NLOS excess (0 with no wall between)
    double noise_m = 0.0;           // this result's white noise
    double reported_range_m = 0.0;  // rtt_ps * c / 2, as the parser will compute it
    std::int64_t rtt_ps = 0;
    double rssi_dbm = 0.0;
    int frames_successful = 0;
};

class FtmSimulator {
public:
    // `aps` is the beacon simulator's AP list (positions, BSSIDs, channels). There
    // is no FTM model in the thesis, so both error models use this one.
    FtmSimulator(const World& world, const std::vector<SimAp>& aps) : world_(world), aps_(aps) {}

    // The per-pair constant bias (deterministic for seed, device, AP).
    double bias_m(std::size_t device, std::size_t ap) const;
    // Every result device i gets, in pcap order.
    std::vector<FtmRx> ranges(std::size_t device) const;
    // Writes <device_dir>/ftm.pcap: the nl80211 family announcement, then one
    // PEER_MEASUREMENT_RESULT per FtmRx. Nothing when FTM is off for the scenario.
    std::vector<StreamWritten> write_device(std::size_t device, const std::filesystem::path& device_dir) const;

private:
    struct Candidate;
    std::vector<Candidate> candidates(std::size_t device) const;
    void finish(std::size_t device, const Candidate& c, std::int64_t t_true_ns, FtmRx& out) const;

    const World& world_;
    const std::vector<SimAp>& aps_;
};

}  // namespace seampos::sim
