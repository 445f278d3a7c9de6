// Simulates beacons (wifi.pcap) and the AP clocks
// for every device of a scenario. docs/sim-wifi.md documents the model and byte layout.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <vector>

#include "tools/sim/ap_clock.hpp"
#include "tools/sim/source_sim.hpp"
#include "tools/sim/wifi_frame.hpp"

namespace seampos::sim {

// One beacon as its AP sent it (the same for every device that hears it).
struct BeaconTx {
    std::int64_t t_tx_ns = 0;   // true time, first bit of the MPDU on air
    std::int64_t ap_tx_ns = 0;  // the AP clock then (vendor IE); TSF = ap_tx_ns / 1000
    std::uint16_t sequence = 0;
};

// An AP with its clock and beacon schedule, built once per recording.
struct SimAp {
    ApSpec spec;
    MacAddress bssid{};
    int freq_mhz = 0;
    std::int64_t tsf_start_us = 0;
    ApClock clock;
    std::vector<BeaconTx> beacons;
};

// One beacon as one device received it: what goes into its pcap record.
struct BeaconRx {
    std::int64_t pcap_ns = 0;  // device CLOCK_MONOTONIC when the host got the frame
    std::size_t ap = 0;
    std::size_t beacon = 0;
    RadiotapFields radiotap;
};

class WifiSimulator {
public:
    WifiSimulator(const World& world, ErrorModel model);
    // Writes device i's files into device_dir (the recording's <id>/ folder).
    std::vector<StreamWritten> write_device(std::size_t device, const std::filesystem::path& device_dir);
    // Ground truth of every AP (position and clock) as the recording's aps.csv.
    StreamWritten write_aps_csv(const std::filesystem::path& file) const;

    // The parts, for tests: the APs, and the beacons device i receives, in pcap order.
    const std::vector<SimAp>& aps() const { return aps_; }
    std::vector<BeaconRx> receive(std::size_t device) const;
    // The beacon MPDU fields of beacon b of AP a as sent.
    BeaconFields beacon_fields(std::size_t a, std::size_t b) const;

private:
    SimAp make_ap(std::size_t index) const;
    bool receive_one(std::size_t device, std::size_t a, std::size_t b, Rng& rng, BeaconRx& out) const;

    const World& world_;
    ErrorModel model_;
    std::optional<ReferenceClock> reference_;  // the Net-time reference WAP, when the APs follow one
    std::vector<SimAp> aps_;
};

}  // namespace seampos::sim
