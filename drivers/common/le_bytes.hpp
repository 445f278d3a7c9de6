// Fixed-order integer reads from byte spans, the one set every decoder uses:
// little-endian for radiotap, 802.11 and little-endian IIO channels, big-endian
// for the cooked capture header and big-endian IIO channels. Callers check
// bounds first; these only assemble bytes. (Netlink and pcap headers are in host
// order and are read with memcpy, not here.)
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>

namespace seampos::drivers {

// n (<= 8) bytes from `at`, least significant first.
inline std::uint64_t le_bytes(std::span<const std::uint8_t> in, std::size_t at, std::size_t n) {
    std::uint64_t v = 0;
    for (std::size_t i = 0; i < n; ++i) v |= static_cast<std::uint64_t>(in[at + i]) << (8 * i);
    return v;
}
inline std::uint16_t le16(std::span<const std::uint8_t> in, std::size_t at) {
    return static_cast<std::uint16_t>(le_bytes(in, at, 2));
}
inline std::uint32_t le32(std::span<const std::uint8_t> in, std::size_t at) {
    return static_cast<std::uint32_t>(le_bytes(in, at, 4));
}
inline std::uint64_t le64(std::span<const std::uint8_t> in, std::size_t at) { return le_bytes(in, at, 8); }

// n (<= 8) bytes from `at`, most significant first.
inline std::uint64_t be_bytes(std::span<const std::uint8_t> in, std::size_t at, std::size_t n) {
    std::uint64_t v = 0;
    for (std::size_t i = 0; i < n; ++i) v = (v << 8) | in[at + i];
    return v;
}
inline std::uint16_t be16(std::span<const std::uint8_t> in, std::size_t at) {
    return static_cast<std::uint16_t>(be_bytes(in, at, 2));
}

}  // namespace seampos::drivers
