// WiFi measurements: beacons heard on a monitor interface and 802.11mc Fine
// Timing Measurement ranges. Plain data; units and clock domains in the names.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "hal/address.hpp"
#include "hal/time.hpp"

namespace seampos::hal {

// The radiotap timestamp field (it_present bit 22), as the radio reported it.
struct RadiotapTimestamp {
    std::uint64_t value = 0;            // in `unit`, in the receiving radio's own clock
    std::int64_t value_ns = 0;          // value converted to ns
    std::optional<std::uint16_t> accuracy;  // in `unit`, when the radio declares it
    std::uint8_t unit = 0;              // 0 ms, 1 us, 2 ns (spec); Linux defines 3 as ns too
    std::uint8_t sampling_position = 0; // 0 first bit of MPDU, 1 PLCP acquisition, ...
    bool counter_32bit = false;
};

// One beacon frame as received.
struct WifiBeacon {
    std::string device;
    MonoTime t_rx;                          // kernel receive time, device CLOCK_MONOTONIC
    MacAddress bssid{};
    std::string ssid;                       // raw bytes (may be non-UTF-8)
    std::uint64_t tsf_us = 0;               // the beacon's TSF field: AP clock, us
    std::uint16_t beacon_interval_tu = 0;   // 1 TU = 1024 us
    std::uint16_t capability = 0;
    std::uint16_t sequence = 0;             // 802.11 sequence number (12 bits)
    std::optional<std::uint64_t> rx_tsft_us;      // radiotap TSFT: receiver MAC clock at first bit
    std::optional<RadiotapTimestamp> rx_timestamp;  // radiotap field 22
    std::optional<int> freq_mhz;            // radiotap channel
    std::optional<int> signal_dbm;          // radiotap antenna signal
    std::optional<double> rate_mbps;
    std::optional<ApTsfTime> t_tx_ap;       // seampos vendor IE: transmit time in the AP clock
    std::optional<int> ds_channel;          // DS Parameter Set IE
};

// One ranging result to an AP: 802.11mc/az FTM through nl80211 peer measurement.
struct WifiRange {
    enum class Method : std::uint8_t { Ftm };
    std::string device;
    MonoTime t;                 // when the result arrived (device CLOCK_MONOTONIC)
    MacAddress bssid{};
    Method method = Method::Ftm;
    double range_m = 0.0;       // from distance_mm, or RTT·c/2 when only RTT is given
    double range_var_m2 = 0.0;  // from the reported spread (dist_variance / rtt_variance)
    std::optional<std::int64_t> rtt_ps;
    int bursts_attempted = 0;
    int bursts_successful = 0;
};

}  // namespace seampos::hal
