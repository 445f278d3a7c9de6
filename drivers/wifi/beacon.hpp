// 802.11 beacon decoding (IEEE 802.11-2020 §9.3.3.2): the management MAC
// header, the fixed fields (TSF timestamp, beacon interval, capability) and the
// information elements: SSID (0), Supported Rates (1), DS Parameter Set (3) and
// Vendor Specific (221), including the seampos transmit-time IE that
// tools/sim/wifi_frame.hpp writes (docs/wifi.md, docs/sim-wifi.md). Pure.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "hal/wifi.hpp"

namespace seampos::drivers::wifi {

// The seampos vendor IE: OUI 5A:5E:A0, OUI type 1, version 1, int64 LE ns.
inline constexpr std::array<std::uint8_t, 3> kSeamposOui = {0x5A, 0x5E, 0xA0};
inline constexpr std::uint8_t kSeamposTxTimeType = 0x01;
inline constexpr std::uint8_t kSeamposTxTimeVersion = 1;
inline constexpr std::size_t kSeamposTxTimeLength = 13;  // OUI 3 + type 1 + version 1 + int64 8

inline constexpr std::uint8_t kIeSsid = 0;
inline constexpr std::uint8_t kIeSupportedRates = 1;
inline constexpr std::uint8_t kIeDsParameterSet = 3;
inline constexpr std::uint8_t kIeExtendedRates = 50;
inline constexpr std::uint8_t kIeVendorSpecific = 221;

enum class BeaconStatus : std::uint8_t {
    Ok,
    NotBeacon,  // a complete frame control of another type/subtype (or protocol version != 0)
    Truncated,  // MAC header, fixed fields or an element run past the end
};
std::string_view to_string(BeaconStatus s);

struct VendorIe {
    std::array<std::uint8_t, 3> oui{};
    std::span<const std::uint8_t> body;  // after the OUI (starts with the OUI type)
};

// What the seampos vendor IE said, when one with its OUI and type is present.
enum class TxTimeIe : std::uint8_t { Absent, Valid, BadLength, BadVersion };

struct BeaconFrame {
    std::uint16_t frame_control = 0;
    std::uint16_t duration = 0;
    hal::MacAddress destination{};
    hal::MacAddress source{};
    hal::MacAddress bssid{};
    std::uint16_t sequence_control = 0;
    std::uint64_t tsf_us = 0;
    std::uint16_t beacon_interval_tu = 0;
    std::uint16_t capability = 0;
    std::optional<std::string> ssid;            // the first SSID element, raw bytes
    std::vector<std::uint8_t> rates_500kbps;    // Supported + Extended Rates, bit 7 = basic rate
    std::optional<int> ds_channel;
    std::vector<VendorIe> vendor_ies;           // spans into the decoded frame
    std::size_t element_count = 0;
    TxTimeIe tx_time_ie = TxTimeIe::Absent;
    std::optional<hal::ApTsfTime> t_tx_ap;      // the seampos IE, when Valid

    std::uint16_t sequence() const { return static_cast<std::uint16_t>(sequence_control >> 4); }
};

struct BeaconResult {
    BeaconStatus status = BeaconStatus::Ok;
    BeaconFrame beacon;  // valid when status == Ok
    bool ok() const { return status == BeaconStatus::Ok; }
};

// Decodes one MPDU WITHOUT its FCS (strip it first when radiotap says it is there).
BeaconResult decode_beacon(std::span<const std::uint8_t> mpdu);

// Walks information elements; returns false when one runs past the end.
// `visit(id, body)` is called for each complete element.
template <class Visit>
bool walk_elements(std::span<const std::uint8_t> ies, Visit&& visit) {
    std::size_t at = 0;
    while (at < ies.size()) {
        if (at + 2 > ies.size()) return false;
        const std::size_t len = ies[at + 1];
        if (at + 2 + len > ies.size()) return false;
        visit(ies[at], ies.subspan(at + 2, len));
        at += 2 + len;
    }
    return true;
}

// The seampos transmit-time IE from a vendor IE's body (after the OUI).
TxTimeIe parse_tx_time_ie(std::span<const std::uint8_t> body_after_oui, std::int64_t& tx_time_ns);

}  // namespace seampos::drivers::wifi
