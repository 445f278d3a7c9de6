// Radiotap beacon and non-beacon frames for the nl80211/monitor tests.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "hal/wifi.hpp"

namespace seampos::test {

// Radiotap (8-byte header, nothing present) + 802.11 management frame of `subtype`
// (8 = beacon, 4 = probe request) with a beacon body: TSF, interval 100 TU, SSID.
inline std::vector<std::uint8_t> radiotap_frame(std::uint8_t subtype, const hal::MacAddress& bssid,
                                                std::uint64_t tsf_us, const std::string& ssid,
                                                std::uint16_t seq = 0) {
    std::vector<std::uint8_t> f{0, 0, 8, 0, 0, 0, 0, 0};
    f.push_back(static_cast<std::uint8_t>(subtype << 4));  // frame control: version 0, type 0 (mgmt)
    f.push_back(0);
    f.push_back(0);
    f.push_back(0);  // duration
    for (int i = 0; i < 6; ++i) f.push_back(0xff);
    f.insert(f.end(), bssid.begin(), bssid.end());
    f.insert(f.end(), bssid.begin(), bssid.end());
    f.push_back(static_cast<std::uint8_t>((seq << 4) & 0xf0));
    f.push_back(static_cast<std::uint8_t>(seq >> 4));
    for (int i = 0; i < 8; ++i) f.push_back(static_cast<std::uint8_t>(tsf_us >> (8 * i)));
    f.push_back(100);
    f.push_back(0);  // beacon interval
    f.push_back(0x01);
    f.push_back(0x04);  // capability: ESS, short slot
    f.push_back(0);
    f.push_back(static_cast<std::uint8_t>(ssid.size()));
    f.insert(f.end(), ssid.begin(), ssid.end());
    return f;
}

}  // namespace seampos::test
