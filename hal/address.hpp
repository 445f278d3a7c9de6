// 48-bit link-layer addresses: a WiFi MAC address (an AP's BSSID, a device's
// interface) and a Bluetooth BD_ADDR. Both are six octets in printed order
// (most significant first); they are distinct types so that a BSSID can never
// be passed where a Bluetooth peer is meant. One parse and one format serve
// every driver, the engine, the daemon and the tools.
#pragma once

#include <array>
#include <compare>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <string_view>

namespace seampos::hal {

// Six octets in printed order. An aggregate, so MacAddress{0x02, 0x5e, ...}
// reads as the address is written. Order is lexicographic over the octets, the
// order of the text form, so maps keyed by address iterate as they print.
template <class Tag>
struct Eui48 {
    std::array<std::uint8_t, 6> octets{};

    static constexpr std::size_t size() { return 6; }
    constexpr std::uint8_t& operator[](std::size_t i) { return octets[i]; }
    constexpr const std::uint8_t& operator[](std::size_t i) const { return octets[i]; }
    constexpr std::uint8_t* data() { return octets.data(); }
    constexpr const std::uint8_t* data() const { return octets.data(); }
    constexpr auto begin() { return octets.begin(); }
    constexpr auto end() { return octets.end(); }
    constexpr auto begin() const { return octets.begin(); }
    constexpr auto end() const { return octets.end(); }

    friend constexpr bool operator==(const Eui48&, const Eui48&) = default;
    friend constexpr auto operator<=>(const Eui48&, const Eui48&) = default;

    // "aa:bb:cc:dd:ee:ff", either case. '-' is accepted in place of every ':'
    // (the IEEE 802 form; the daemon's configuration has always allowed it),
    // but not a mix. Anything else, surrounding spaces included, is empty.
    static constexpr std::optional<Eui48> parse(std::string_view text);
};

struct MacAddressTag;
struct BdAddrTag;
using MacAddress = Eui48<MacAddressTag>;
using BdAddr = Eui48<BdAddrTag>;

namespace address_detail {
constexpr int hex_value(char c) {
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    return -1;
}
}  // namespace address_detail

template <class Tag>
constexpr std::optional<Eui48<Tag>> Eui48<Tag>::parse(std::string_view text) {
    constexpr std::size_t kTextSize = 17;  // six pairs, five separators
    if (text.size() != kTextSize) return std::nullopt;
    const char sep = text[2];
    if (sep != ':' && sep != '-') return std::nullopt;
    Eui48 out;
    for (std::size_t i = 0; i < 6; ++i) {
        const std::size_t at = i * 3;
        if (i > 0 && text[at - 1] != sep) return std::nullopt;
        const int hi = address_detail::hex_value(text[at]);
        const int lo = address_detail::hex_value(text[at + 1]);
        if (hi < 0 || lo < 0) return std::nullopt;
        out.octets[i] = static_cast<std::uint8_t>(hi * 16 + lo);
    }
    return out;
}

// Lower case, colon-separated: "02:5e:a0:00:01:01", as iw prints a BSSID.
template <class Tag>
std::string to_string(const Eui48<Tag>& address) {
    constexpr char kDigits[] = "0123456789abcdef";
    std::string out(17, ':');
    for (std::size_t i = 0; i < 6; ++i) {
        out[i * 3] = kDigits[address.octets[i] >> 4];
        out[i * 3 + 1] = kDigits[address.octets[i] & 0x0f];
    }
    return out;
}

}  // namespace seampos::hal

template <class Tag>
struct std::hash<seampos::hal::Eui48<Tag>> {
    std::size_t operator()(const seampos::hal::Eui48<Tag>& a) const noexcept {
        std::uint64_t v = 0;
        for (const std::uint8_t o : a.octets) v = v << 8 | o;
        return std::hash<std::uint64_t>{}(v);
    }
};
