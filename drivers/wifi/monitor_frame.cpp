#include "drivers/wifi/monitor_frame.hpp"

#include <zlib.h>

#include <array>
#include <string_view>

#include "drivers/wifi/beacon.hpp"
#include "drivers/common/le_bytes.hpp"
#include "drivers/wifi/radiotap.hpp"

namespace seampos::drivers::wifi {

namespace {

constexpr std::size_t kFcsLength = 4;

// The 802.11 FCS is the IEEE CRC-32 of the MPDU, sent least significant byte first.
bool fcs_matches(std::span<const std::uint8_t> mpdu_with_fcs) {
    const std::size_t body = mpdu_with_fcs.size() - kFcsLength;
    const uLong crc = crc32(crc32(0L, Z_NULL, 0), mpdu_with_fcs.data(), static_cast<uInt>(body));
    return static_cast<std::uint32_t>(crc) == le32(mpdu_with_fcs, body);
}

hal::WifiBeacon to_beacon(const Radiotap& rt, const BeaconFrame& b, hal::MonoTime t_rx,
                          const std::string& device) {
    hal::WifiBeacon out;
    out.device = device;
    out.t_rx = t_rx;
    out.bssid = b.bssid;
    out.ssid = b.ssid.value_or(std::string());
    out.tsf_us = b.tsf_us;
    out.beacon_interval_tu = b.beacon_interval_tu;
    out.capability = b.capability;
    out.sequence = b.sequence();
    out.rx_tsft_us = rt.tsft_us;
    out.rx_timestamp = rt.timestamp;
    if (rt.channel_freq_mhz) out.freq_mhz = *rt.channel_freq_mhz;
    if (rt.dbm_antsignal) out.signal_dbm = *rt.dbm_antsignal;
    if (rt.rate_500kbps) out.rate_mbps = *rt.rate_500kbps * 0.5;
    out.t_tx_ap = b.t_tx_ap;
    out.ds_channel = b.ds_channel;
    return out;
}

}  // namespace

std::optional<hal::WifiBeacon> decode_monitor_frame(std::span<const std::uint8_t> frame,
                                                    hal::MonoTime t_rx, const std::string& device,
                                                    FrameCounters& counters) {
    ++counters.frames;
    const RadiotapResult rt = decode_radiotap(frame);
    if (!rt.ok()) {
        ++counters.bad_radiotap;
        return std::nullopt;
    }
    std::span<const std::uint8_t> mpdu = frame.subspan(rt.header.length);
    if (rt.header.bad_fcs()) {
        ++counters.bad_fcs;
        return std::nullopt;
    }
    if (rt.header.fcs_at_end()) {
        if (mpdu.size() < kFcsLength) {
            ++counters.truncated;
            return std::nullopt;
        }
        // A frame cut short (snap length, a short read) fails here too: counted as bad FCS.
        if (!fcs_matches(mpdu)) {
            ++counters.bad_fcs;
            return std::nullopt;
        }
        mpdu = mpdu.first(mpdu.size() - kFcsLength);
    }
    const BeaconResult b = decode_beacon(mpdu);
    if (b.status == BeaconStatus::NotBeacon) {
        ++counters.not_beacon;
        return std::nullopt;
    }
    if (!b.ok()) {
        ++counters.truncated;
        return std::nullopt;
    }
    if (b.beacon.tx_time_ie == TxTimeIe::BadLength || b.beacon.tx_time_ie == TxTimeIe::BadVersion) {
        ++counters.bad_vendor_ie;
    }
    ++counters.beacons;
    return to_beacon(rt.header, b.beacon, t_rx, device);
}

namespace {

struct FrameCounterInfo {
    std::string_view name;
    std::string_view prefixed_name;
    std::uint64_t FrameCounters::*field;
    std::string_view meaning;
};

constexpr std::array<FrameCounterInfo, 7> kFrameCounterInfo{{
    {"frames", "wifi_frames", &FrameCounters::frames, "802.11 frames read"},
    {"beacons", "wifi_beacons", &FrameCounters::beacons, "beacons decoded and emitted"},
    {"not_beacon", "wifi_not_beacon", &FrameCounters::not_beacon, "frames that are not beacons, ignored"},
    {"bad_radiotap", "wifi_bad_radiotap", &FrameCounters::bad_radiotap,
     "frames with a malformed radiotap header, dropped"},
    {"truncated", "wifi_truncated", &FrameCounters::truncated,
     "frames shorter than their headers say, dropped"},
    {"bad_fcs", "wifi_bad_fcs", &FrameCounters::bad_fcs, "frames whose FCS failed, dropped"},
    {"bad_vendor_ie", "wifi_bad_vendor_ie", &FrameCounters::bad_vendor_ie,
     "beacons with a malformed seampos vendor element (its timing ignored)"},
}};

}  // namespace

hal::CounterList list_counters(const FrameCounters& c, bool prefixed) {
    hal::CounterList out;
    out.reserve(kFrameCounterInfo.size());
    for (const auto& info : kFrameCounterInfo) {
        out.push_back({prefixed ? info.prefixed_name : info.name, c.*info.field, info.meaning});
    }
    return out;
}

}  // namespace seampos::drivers::wifi
