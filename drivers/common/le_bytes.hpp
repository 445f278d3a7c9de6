// Little-endian reads from byte spans for the radiotap and 802.11 decoders.
// Callers check bounds first; these only assemble bytes.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>

namespace seampos::drivers::wifi {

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

}  // namespace seampos::drivers::wifi
