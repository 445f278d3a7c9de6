// Radiotap header decoding (https://www.radiotap.org, version 0): the presence
// bitmap chain (bit 31 extends it), namespaces (bit 29 returns to the radiotap
// namespace, bit 30 enters a vendor namespace that is skipped by its
// skip_length), natural alignment of every field relative to the header start,
// and fields 0..22. Pure functions over bytes; docs/wifi.md describes what is
// read, what stops a walk and how it is counted.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string_view>

#include "hal/wifi.hpp"

namespace seampos::drivers::wifi {

// Radiotap namespace field bits (radiotap.org "Defined fields").
enum RadiotapBit : unsigned {
    kRtTsft = 0, kRtFlags = 1, kRtRate = 2, kRtChannel = 3, kRtFhss = 4,
    kRtDbmAntSignal = 5, kRtDbmAntNoise = 6, kRtLockQuality = 7, kRtTxAttenuation = 8,
    kRtDbTxAttenuation = 9, kRtDbmTxPower = 10, kRtAntenna = 11, kRtDbAntSignal = 12,
    kRtDbAntNoise = 13, kRtRxFlags = 14, kRtTxFlags = 15, kRtRtsRetries = 16,
    kRtDataRetries = 17, kRtXChannel = 18, kRtMcs = 19, kRtAmpdu = 20, kRtVht = 21,
    kRtTimestamp = 22, kRtRadiotapNamespace = 29, kRtVendorNamespace = 30, kRtExt = 31,
};

// FLAGS field (bit 1) bits used here.
inline constexpr std::uint8_t kRtFlagFcsAtEnd = 0x10;  // the frame ends with its 4-byte FCS
inline constexpr std::uint8_t kRtFlagBadFcs = 0x40;    // the receiver found the FCS wrong

// TIMESTAMP field (bit 22) flags byte.
inline constexpr std::uint8_t kRtTsFlag32Bit = 0x01;
inline constexpr std::uint8_t kRtTsFlagAccuracy = 0x02;

enum class RadiotapStatus : std::uint8_t {
    Ok,
    TooShort,           // fewer than 8 bytes, or fewer than it_len
    BadVersion,         // it_version != 0
    BadLength,          // it_len below the 8-byte fixed header
    PresentPastLength,  // the it_present chain runs past it_len
    FieldPastLength,    // a field (or a vendor namespace's data) runs past it_len
};
std::string_view to_string(RadiotapStatus s);

// Alignment and size of one field; align 0 means "unknown".
struct FieldLayout {
    std::uint8_t align = 0;
    std::uint8_t size = 0;
};
// The layout of radiotap namespace bit `bit` (0..22 known; others unknown).
FieldLayout radiotap_field_layout(unsigned bit);

// A vendor namespace whose fields the caller knows (by OUI and sub-namespace);
// any other vendor namespace is visited once as a whole (`is_vendor_blob`).
struct VendorNamespaceLayout {
    std::array<std::uint8_t, 3> oui{};
    std::uint8_t sub_namespace = 0;
    std::span<const FieldLayout> fields;  // indexed by bit (across the namespace's words)
};

// Replaces the layout of one radiotap-namespace bit (the radiotap-library's
// "overrides", used by its test vectors to read bit 14 as a 4-byte FCS).
struct FieldOverride {
    unsigned bit = 0;
    FieldLayout layout;
};

struct RadiotapWalkOptions {
    std::span<const VendorNamespaceLayout> vendor_namespaces;
    std::span<const FieldOverride> overrides;
};

// One field met by the walk.
struct RadiotapField {
    unsigned bit = 0;            // bit index within its namespace, counted across words
    std::size_t offset = 0;      // from the start of the radiotap header
    std::span<const std::uint8_t> data;
    bool in_radiotap_ns = true;  // false: a field of a known vendor namespace
    std::size_t ns_index = 0;    // 0 for the first namespace, +1 at every namespace switch
    bool is_vendor_blob = false;  // an unknown vendor namespace: data = 6-byte header + its data
    const VendorNamespaceLayout* vendor = nullptr;  // the known vendor namespace, if any
};

// Walks the fields in order. next() gives each field, then nothing: status()
// then says whether the walk ended cleanly (Ok) or on malformed data. An
// unknown bit in the radiotap namespace ends the walk with Ok (its size cannot
// be known): `stopped_at_unknown()` tells.
class RadiotapWalker {
public:
    explicit RadiotapWalker(std::span<const std::uint8_t> frame, RadiotapWalkOptions options = {});
    std::optional<RadiotapField> next();
    RadiotapStatus status() const { return status_; }
    std::size_t length() const { return length_; }  // it_len (0 when the header was refused)
    std::optional<unsigned> stopped_at_unknown() const { return unknown_bit_; }
    std::size_t radiotap_namespace_switches() const { return radiotap_switches_; }

private:
    bool next_word();
    bool step_special(unsigned bit_in_word);
    std::optional<RadiotapField> switch_namespace(unsigned bit_in_word);
    std::optional<FieldLayout> layout_for(unsigned bit) const;
    std::optional<RadiotapField> take(FieldLayout layout);

    std::span<const std::uint8_t> header_;  // it_len bytes
    RadiotapWalkOptions options_;
    RadiotapStatus status_ = RadiotapStatus::Ok;
    std::size_t length_ = 0;
    std::size_t word_offset_ = 4;  // offset of the current it_present word
    std::uint32_t word_ = 0;
    unsigned bit_in_word_ = 0;
    unsigned bit_base_ = 0;        // namespace bit index of the current word's bit 0
    std::size_t at_ = 0;           // next field's (unaligned) offset
    std::size_t ns_data_end_ = 0;  // end of the current vendor namespace's data
    std::size_t ns_index_ = 0;
    bool reset_on_ext_ = false;
    bool in_radiotap_ns_ = true;
    const VendorNamespaceLayout* vendor_ = nullptr;  // known vendor namespace, or null
    bool done_ = false;
    std::optional<unsigned> unknown_bit_;
    std::size_t radiotap_switches_ = 0;
};

struct RadiotapMcs {
    std::uint8_t known = 0;
    std::uint8_t flags = 0;
    std::uint8_t index = 0;
};
struct RadiotapAmpdu {
    std::uint32_t reference = 0;
    std::uint16_t flags = 0;
    std::uint8_t delimiter_crc = 0;
};
struct RadiotapVht {
    std::uint16_t known = 0;
    std::uint8_t flags = 0;
    std::uint8_t bandwidth = 0;
    std::array<std::uint8_t, 4> mcs_nss{};
    std::uint8_t coding = 0;
    std::uint8_t group_id = 0;
    std::uint16_t partial_aid = 0;
};

// The radiotap-namespace fields of the FIRST namespace (later radiotap
// namespaces repeat per-antenna fields; only their count is kept).
struct Radiotap {
    std::size_t length = 0;  // it_len: the 802.11 frame starts here
    std::optional<std::uint64_t> tsft_us;
    std::optional<std::uint8_t> flags;
    std::optional<std::uint8_t> rate_500kbps;
    std::optional<std::uint16_t> channel_freq_mhz;
    std::optional<std::uint16_t> channel_flags;
    std::optional<std::uint16_t> fhss;
    std::optional<std::int8_t> dbm_antsignal;
    std::optional<std::int8_t> dbm_antnoise;
    std::optional<std::uint16_t> lock_quality;
    std::optional<std::uint16_t> tx_attenuation;
    std::optional<std::uint16_t> db_tx_attenuation;
    std::optional<std::int8_t> dbm_tx_power;
    std::optional<std::uint8_t> antenna;
    std::optional<std::uint8_t> db_antsignal;
    std::optional<std::uint8_t> db_antnoise;
    std::optional<std::uint16_t> rx_flags;
    std::optional<std::uint16_t> tx_flags;
    std::optional<std::uint8_t> rts_retries;
    std::optional<std::uint8_t> data_retries;
    std::optional<RadiotapMcs> mcs;
    std::optional<RadiotapAmpdu> ampdu;
    std::optional<RadiotapVht> vht;
    // Field 22 as sent; `timestamp` is set only when its unit is known (0, 1, 2 or 3).
    std::optional<std::uint64_t> timestamp_raw;
    std::uint8_t timestamp_unit_position = 0;
    std::uint8_t timestamp_flags = 0;
    std::optional<hal::RadiotapTimestamp> timestamp;
    bool timestamp_unit_linux_ns = false;  // unit 3: Linux's ns code, not the spec's 2
    std::size_t extra_radiotap_namespaces = 0;  // namespaces after the first (per-antenna)
    std::size_t vendor_namespaces = 0;          // unknown vendor namespaces skipped
    std::optional<unsigned> stopped_at_unknown_bit;  // an unknown bit ended the walk there

    bool fcs_at_end() const { return flags && (*flags & kRtFlagFcsAtEnd) != 0; }
    bool bad_fcs() const { return flags && (*flags & kRtFlagBadFcs) != 0; }
};

struct RadiotapResult {
    RadiotapStatus status = RadiotapStatus::Ok;
    Radiotap header;  // what was read before any error
    bool ok() const { return status == RadiotapStatus::Ok; }
};

// Decodes the radiotap header at the start of `frame` (which may continue with
// the 802.11 frame).
RadiotapResult decode_radiotap(std::span<const std::uint8_t> frame);

// Timestamp unit code -> ns per unit: 0 ms, 1 us, 2 ns (radiotap.org), 3 ns
// (Linux's IEEE80211_RADIOTAP_TIMESTAMP_UNIT_NS); nothing for other codes.
std::optional<std::int64_t> timestamp_unit_ns(std::uint8_t unit);

}  // namespace seampos::drivers::wifi
