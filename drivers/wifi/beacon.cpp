#include "drivers/wifi/beacon.hpp"

#include <algorithm>

#include "drivers/common/le_bytes.hpp"

namespace seampos::drivers::wifi {

namespace {

constexpr std::size_t kMacHeader = 24;  // FC, duration, 3 addresses, sequence control
constexpr std::size_t kHtControl = 4;   // present in a management frame when the +HTC/Order bit is set
constexpr std::size_t kFixedFields = 12;
constexpr std::uint16_t kFcOrder = 0x8000;

hal::MacAddress mac_at(std::span<const std::uint8_t> in, std::size_t at) {
    hal::MacAddress m{};
    std::copy_n(in.begin() + static_cast<std::ptrdiff_t>(at), m.size(), m.begin());
    return m;
}

bool is_beacon(std::uint16_t fc) {
    const unsigned version = fc & 0x3U;
    const unsigned type = (fc >> 2) & 0x3U;
    const unsigned subtype = (fc >> 4) & 0xFU;
    return version == 0 && type == 0 && subtype == 8;
}

void on_vendor_ie(std::span<const std::uint8_t> body, BeaconFrame& b) {
    if (body.size() < 3) return;  // no OUI: nothing to keep
    const VendorIe v{{body[0], body[1], body[2]}, body.subspan(3)};
    b.vendor_ies.push_back(v);
    if (v.oui != kSeamposOui || b.tx_time_ie == TxTimeIe::Valid) return;
    std::int64_t t = 0;
    const TxTimeIe what = parse_tx_time_ie(v.body, t);
    if (what == TxTimeIe::Absent) return;
    b.tx_time_ie = what;
    if (what == TxTimeIe::Valid) b.t_tx_ap = hal::ap_tsf_from_ns(t);
}

void on_element(std::uint8_t id, std::span<const std::uint8_t> body, BeaconFrame& b) {
    ++b.element_count;
    switch (id) {
        case kIeSsid:
            if (!b.ssid) b.ssid = std::string(body.begin(), body.end());
            break;
        case kIeSupportedRates:
        case kIeExtendedRates:
            b.rates_500kbps.insert(b.rates_500kbps.end(), body.begin(), body.end());
            break;
        case kIeDsParameterSet:
            if (body.size() == 1 && !b.ds_channel) b.ds_channel = body[0];
            break;
        case kIeVendorSpecific: on_vendor_ie(body, b); break;
        default: break;
    }
}

}  // namespace

std::string_view to_string(BeaconStatus s) {
    switch (s) {
        case BeaconStatus::Ok: return "ok";
        case BeaconStatus::NotBeacon: return "not a beacon";
        case BeaconStatus::Truncated: return "truncated";
    }
    return "?";
}

TxTimeIe parse_tx_time_ie(std::span<const std::uint8_t> body_after_oui, std::int64_t& tx_time_ns) {
    if (body_after_oui.empty() || body_after_oui[0] != kSeamposTxTimeType) return TxTimeIe::Absent;
    if (body_after_oui.size() < 2) return TxTimeIe::BadLength;
    if (body_after_oui[1] != kSeamposTxTimeVersion) return TxTimeIe::BadVersion;
    if (body_after_oui.size() + 3 != kSeamposTxTimeLength) return TxTimeIe::BadLength;
    tx_time_ns = static_cast<std::int64_t>(le64(body_after_oui, 2));
    return TxTimeIe::Valid;
}

BeaconResult decode_beacon(std::span<const std::uint8_t> mpdu) {
    BeaconResult r;
    if (mpdu.size() < 2) {
        r.status = BeaconStatus::Truncated;
        return r;
    }
    BeaconFrame& b = r.beacon;
    b.frame_control = le16(mpdu, 0);
    if (!is_beacon(b.frame_control)) {
        r.status = BeaconStatus::NotBeacon;
        return r;
    }
    const std::size_t header = kMacHeader + ((b.frame_control & kFcOrder) != 0 ? kHtControl : 0);
    if (mpdu.size() < header + kFixedFields) {
        r.status = BeaconStatus::Truncated;
        return r;
    }
    b.duration = le16(mpdu, 2);
    b.destination = mac_at(mpdu, 4);
    b.source = mac_at(mpdu, 10);
    b.bssid = mac_at(mpdu, 16);
    b.sequence_control = le16(mpdu, 22);
    b.tsf_us = le64(mpdu, header);
    b.beacon_interval_tu = le16(mpdu, header + 8);
    b.capability = le16(mpdu, header + 10);
    const bool complete = walk_elements(mpdu.subspan(header + kFixedFields),
                                        [&](std::uint8_t id, std::span<const std::uint8_t> body) {
                                            on_element(id, body, b);
                                        });
    if (!complete) r.status = BeaconStatus::Truncated;
    return r;
}

}  // namespace seampos::drivers::wifi
