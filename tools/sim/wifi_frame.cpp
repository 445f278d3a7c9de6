#include "tools/sim/wifi_frame.hpp"

#include <stdexcept>

#include <zlib.h>

namespace seampos::sim {

namespace {

// Radiotap it_present: TSFT(0) FLAGS(1) RATE(2) CHANNEL(3) DBM_ANTSIGNAL(5) TIMESTAMP(22).
constexpr std::uint32_t kPresent = (1U << 0) | (1U << 1) | (1U << 2) | (1U << 3) | (1U << 5) | (1U << 22);

void put_le(std::vector<std::uint8_t>& out, std::uint64_t v, int bytes) {
    for (int i = 0; i < bytes; ++i) out.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
}

void put_ie(std::vector<std::uint8_t>& out, std::uint8_t id, std::span<const std::uint8_t> body) {
    out.push_back(id);
    out.push_back(static_cast<std::uint8_t>(body.size()));
    out.insert(out.end(), body.begin(), body.end());
}

std::uint64_t get_le(std::span<const std::uint8_t> in, std::size_t at, int bytes) {
    std::uint64_t v = 0;
    for (int i = 0; i < bytes; ++i) v |= static_cast<std::uint64_t>(in[at + static_cast<std::size_t>(i)]) << (8 * i);
    return v;
}

// Basic rates are marked by bit 7 (0x80), in 500 kb/s units.
constexpr std::uint8_t kRates24[] = {0x82, 0x84, 0x8B, 0x96};  // 1 2 5.5 11 Mb/s (802.11b)
constexpr std::uint8_t kRates5[] = {0x8C, 0x12, 0x98, 0x24, 0xB0, 0x48, 0x60, 0x6C};  // 6..54 Mb/s
constexpr std::size_t kMacHeader = 24;
constexpr std::size_t kFixedFields = 12;  // timestamp, beacon interval, capability

}  // namespace

MacAddress parse_mac(std::string_view text) {
    const auto mac = MacAddress::parse(text);
    if (!mac) throw std::invalid_argument("not a MAC address: " + std::string(text));
    return *mac;
}

std::vector<std::uint8_t> encode_radiotap(const RadiotapFields& r) {
    std::vector<std::uint8_t> out;
    out.reserve(kRadiotapLength);
    out.push_back(0);  // it_version
    out.push_back(0);  // it_pad
    put_le(out, kRadiotapLength, 2);
    put_le(out, kPresent, 4);
    put_le(out, r.tsft_us, 8);  // offset 8 (8-aligned)
    out.push_back(r.flags);     // 16
    out.push_back(r.rate_500kbps);  // 17
    put_le(out, r.channel_freq_mhz, 2);  // 18 (2-aligned)
    put_le(out, r.channel_flags, 2);     // 20
    out.push_back(static_cast<std::uint8_t>(r.dbm_antsignal));  // 22
    out.push_back(0);  // 23: pad, the timestamp field is 8-aligned
    put_le(out, r.timestamp, 8);           // 24
    put_le(out, r.timestamp_accuracy, 2);  // 32
    out.push_back(r.timestamp_unit_pos);   // 34
    out.push_back(r.timestamp_flags);      // 35
    return out;
}

std::vector<std::uint8_t> encode_beacon(const BeaconFields& b, bool with_fcs) {
    if (b.ssid.size() > 32) throw std::invalid_argument("SSID longer than 32 bytes: " + b.ssid);
    std::vector<std::uint8_t> out;
    out.reserve(128);
    out.push_back(0x80);  // frame control: management, beacon
    out.push_back(0x00);
    put_le(out, 0, 2);    // duration
    for (int i = 0; i < 6; ++i) out.push_back(0xFF);  // DA: broadcast
    out.insert(out.end(), b.bssid.begin(), b.bssid.end());  // SA
    out.insert(out.end(), b.bssid.begin(), b.bssid.end());  // BSSID
    put_le(out, static_cast<std::uint64_t>(b.sequence & 0x0FFFU) << 4, 2);  // fragment 0
    put_le(out, b.tsf_us, 8);
    put_le(out, b.beacon_interval_tu, 2);
    put_le(out, b.capability, 2);
    const auto* ssid = reinterpret_cast<const std::uint8_t*>(b.ssid.data());
    put_ie(out, 0, {ssid, b.ssid.size()});
    if (b.five_ghz) put_ie(out, 1, kRates5);
    else put_ie(out, 1, kRates24);
    const std::uint8_t ds[] = {b.channel};
    put_ie(out, 3, ds);
    if (b.tx_time_ns) {
        std::vector<std::uint8_t> v(kSeamposOui.begin(), kSeamposOui.end());
        v.push_back(kTxTimeIeType);
        v.push_back(kTxTimeIeVersion);
        put_le(v, static_cast<std::uint64_t>(*b.tx_time_ns), 8);
        put_ie(out, 221, v);
    }
    if (with_fcs) {
        const uLong crc = crc32(crc32(0L, Z_NULL, 0), out.data(), static_cast<uInt>(out.size()));
        put_le(out, static_cast<std::uint64_t>(crc), 4);
    }
    return out;
}

std::vector<std::uint8_t> encode_frame(const RadiotapFields& r, const BeaconFields& b) {
    std::vector<std::uint8_t> out = encode_radiotap(r);
    const std::vector<std::uint8_t> mpdu = encode_beacon(b, (r.flags & 0x10) != 0);
    out.insert(out.end(), mpdu.begin(), mpdu.end());
    return out;
}

std::optional<std::int64_t> find_tx_time_ie(std::span<const std::uint8_t> mpdu, bool has_fcs) {
    std::size_t end = mpdu.size();
    if (has_fcs) {
        if (end < 4) return std::nullopt;
        end -= 4;
    }
    std::size_t at = kMacHeader + kFixedFields;
    while (at + 2 <= end) {
        const std::uint8_t id = mpdu[at];
        const std::size_t len = mpdu[at + 1];
        if (at + 2 + len > end) return std::nullopt;  // truncated element
        const std::size_t body = at + 2;
        if (id == 221 && len >= 13 && mpdu[body] == kSeamposOui[0] && mpdu[body + 1] == kSeamposOui[1] &&
            mpdu[body + 2] == kSeamposOui[2] && mpdu[body + 3] == kTxTimeIeType &&
            mpdu[body + 4] == kTxTimeIeVersion) {
            return static_cast<std::int64_t>(get_le(mpdu, body + 5, 8));
        }
        at = body + len;
    }
    return std::nullopt;
}

int standard_channel_freq_mhz(int channel) {
    if (channel >= 1 && channel <= 13) return 2407 + 5 * channel;
    if (channel == 14) return 2484;
    if (channel >= 32 && channel <= 177) return 5000 + 5 * channel;
    return 0;
}

std::uint16_t channel_flags_for(int freq_mhz) {
    // radiotap channel flags: 0x0020 CCK, 0x0040 OFDM, 0x0080 2 GHz, 0x0100 5 GHz.
    return freq_mhz < 3000 ? std::uint16_t{0x00A0} : std::uint16_t{0x0140};
}

std::uint8_t beacon_rate_500kbps(int freq_mhz) { return freq_mhz < 3000 ? 2 : 12; }

}  // namespace seampos::sim
