// Byte encoding of the simulated beacons: a radiotap header (TSFT, FLAGS, RATE,
// CHANNEL, DBM_ANTSIGNAL, TIMESTAMP) followed by an 802.11 beacon MPDU with the
// seampos vendor-specific IE and the FCS. docs/sim-wifi.md gives every offset.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "hal/address.hpp"

namespace seampos::sim {

using hal::MacAddress;

// "02:5E:A0:00:01:01" -> bytes (hal::MacAddress::parse); throws
// std::invalid_argument on anything it refuses.
MacAddress parse_mac(std::string_view text);

// The seampos vendor-specific IE (element ID 221): OUI 5A:5E:A0 (an unregistered
// value in the IEEE CID quadrant, second hex digit A; see docs/sim-wifi.md),
// OUI type 0x01 = beacon transmit time, then a version byte and the int64
// little-endian transmit time in the AP clock, ns.
inline constexpr std::array<std::uint8_t, 3> kSeamposOui = {0x5A, 0x5E, 0xA0};
inline constexpr std::uint8_t kTxTimeIeType = 0x01;
inline constexpr std::uint8_t kTxTimeIeVersion = 1;

// Radiotap timestamp field (it_present bit 22) unit/position byte: unit in bits
// 0-3 (radiotap.org: 0 ms, 1 us, 2 ns; Linux's header uses 3 for ns), sampling
// position in bits 4-7 (0 = first bit of the MPDU).
inline constexpr std::uint8_t kTimestampUnitUs = 1;
inline constexpr std::uint8_t kTimestampUnitNs = 2;
inline constexpr std::uint8_t kTimestampFlagAccuracy = 0x02;

struct RadiotapFields {
    std::uint64_t tsft_us = 0;            // receiver's TSF when the MPDU's first bit arrived
    std::uint8_t flags = 0x10;            // 0x10: the frame ends with its FCS
    std::uint8_t rate_500kbps = 2;        // 1 Mb/s
    std::uint16_t channel_freq_mhz = 2437;
    std::uint16_t channel_flags = 0x00A0;  // 2 GHz | CCK
    std::int8_t dbm_antsignal = -60;
    std::uint64_t timestamp = 0;           // receive time (unit below)
    std::uint16_t timestamp_accuracy = 0;  // in the timestamp's unit
    std::uint8_t timestamp_unit_pos = kTimestampUnitNs;  // position 0: first bit of the MPDU
    std::uint8_t timestamp_flags = kTimestampFlagAccuracy;  // 64-bit counter, accuracy known
};

struct BeaconFields {
    MacAddress bssid{};
    std::string ssid;                 // at most 32 bytes
    std::uint8_t channel = 6;         // DS parameter set
    bool five_ghz = false;            // picks the supported-rates set
    std::uint16_t sequence = 0;       // 12-bit sequence number
    std::uint64_t tsf_us = 0;         // the AP's TSF at transmission
    std::uint16_t beacon_interval_tu = 100;
    std::uint16_t capability = 0x0001;  // ESS
    std::optional<std::int64_t> tx_time_ns;  // the vendor IE; absent under --error-model realistic
};

inline constexpr std::size_t kRadiotapLength = 36;

std::vector<std::uint8_t> encode_radiotap(const RadiotapFields& r);
// The MPDU: MAC header, beacon body, FCS (CRC-32, little-endian) when with_fcs.
std::vector<std::uint8_t> encode_beacon(const BeaconFields& b, bool with_fcs = true);
// radiotap + MPDU, as a monitor interface delivers it.
std::vector<std::uint8_t> encode_frame(const RadiotapFields& r, const BeaconFields& b);

// The transmit time from a beacon MPDU's seampos vendor IE, if it carries one of a
// version this code knows. The MPDU may or may not end with an FCS (has_fcs).
std::optional<std::int64_t> find_tx_time_ie(std::span<const std::uint8_t> mpdu, bool has_fcs);

// Standard channel plan: 1-13 -> 2407 + 5 ch, 14 -> 2484, 32-177 -> 5000 + 5 ch. 0 if unknown.
int standard_channel_freq_mhz(int channel);
// Radiotap channel flags and beacon rate for a frequency: 2.4 GHz CCK 1 Mb/s, 5 GHz OFDM 6 Mb/s.
std::uint16_t channel_flags_for(int freq_mhz);
std::uint8_t beacon_rate_500kbps(int freq_mhz);

}  // namespace seampos::sim
