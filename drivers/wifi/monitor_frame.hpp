// One frame as a monitor interface delivers it (radiotap header + 802.11 frame)
// to a WifiBeacon. Pure: the live AF_PACKET source, the pcap replay and the fuzz
// target all call this. Frames that are not beacons, or are truncated or
// inconsistent, give nothing and are counted by reason.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string>

#include "hal/counter_list.hpp"
#include "hal/wifi.hpp"

namespace seampos::drivers::wifi {

struct FrameCounters {
    std::uint64_t frames = 0;
    std::uint64_t beacons = 0;
    std::uint64_t not_beacon = 0;     // a valid frame of another type/subtype
    std::uint64_t bad_radiotap = 0;   // truncated header, bad version/length, misaligned field past the end
    std::uint64_t truncated = 0;      // 802.11 header, fixed fields or an IE run past the end
    std::uint64_t bad_fcs = 0;        // radiotap flags a bad FCS, or the CRC-32 we check does not match
    std::uint64_t bad_vendor_ie = 0;  // a seampos vendor IE with the wrong length or version (beacon kept)
};

// The decoder's counters with their meanings, for a source's counters(): as
// "frames", "beacons", ... (the monitor source), or `prefixed` as "wifi_frames",
// ... (the replay source, beside its other streams).
hal::CounterList list_counters(const FrameCounters& c, bool prefixed = false);

std::optional<hal::WifiBeacon> decode_monitor_frame(std::span<const std::uint8_t> frame,
                                                    hal::MonoTime t_rx, const std::string& device,
                                                    FrameCounters& counters);

}  // namespace seampos::drivers::wifi
