#include "drivers/wifi/radiotap.hpp"

#include <limits>

#include "drivers/common/le_bytes.hpp"

namespace seampos::drivers::wifi {

namespace {

// radiotap.org "Defined fields", plus the suggested XChannel (18) and the HE
// fields 23..27 whose sizes are fixed, so a walk can step over them. Bit 28
// (TLV) and higher end a walk: their size is not in the bitmap.
constexpr FieldLayout kRadiotapLayouts[] = {
    {8, 8},   // 0 TSFT u64
    {1, 1},   // 1 FLAGS
    {1, 1},   // 2 RATE (500 kb/s)
    {2, 4},   // 3 CHANNEL u16 freq, u16 flags
    {2, 2},   // 4 FHSS u8 hop set, u8 pattern
    {1, 1},   // 5 DBM_ANTSIGNAL s8
    {1, 1},   // 6 DBM_ANTNOISE s8
    {2, 2},   // 7 LOCK_QUALITY u16
    {2, 2},   // 8 TX_ATTENUATION u16
    {2, 2},   // 9 DB_TX_ATTENUATION u16
    {1, 1},   // 10 DBM_TX_POWER s8
    {1, 1},   // 11 ANTENNA u8
    {1, 1},   // 12 DB_ANTSIGNAL u8
    {1, 1},   // 13 DB_ANTNOISE u8
    {2, 2},   // 14 RX_FLAGS u16
    {2, 2},   // 15 TX_FLAGS u16
    {1, 1},   // 16 RTS_RETRIES u8
    {1, 1},   // 17 DATA_RETRIES u8
    {4, 8},   // 18 XChannel u32 flags, u16 freq, u8 channel, u8 maxpower
    {1, 3},   // 19 MCS u8 known, u8 flags, u8 mcs
    {4, 8},   // 20 A-MPDU u32 reference, u16 flags, u8 delimiter CRC, u8 reserved
    {2, 12},  // 21 VHT
    {8, 12},  // 22 TIMESTAMP u64, u16 accuracy, u8 unit/position, u8 flags
    {2, 12},  // 23 HE
    {2, 12},  // 24 HE-MU
    {2, 6},   // 25 HE-MU-other-user
    {1, 1},   // 26 0-length-PSDU
    {2, 4},   // 27 L-SIG
};

std::size_t align_up(std::size_t at, std::size_t align) {
    const std::size_t pad = at % align;
    return pad == 0 ? at : at + (align - pad);
}

}  // namespace

std::string_view to_string(RadiotapStatus s) {
    switch (s) {
        case RadiotapStatus::Ok: return "ok";
        case RadiotapStatus::TooShort: return "shorter than its radiotap header";
        case RadiotapStatus::BadVersion: return "radiotap version is not 0";
        case RadiotapStatus::BadLength: return "radiotap length below 8";
        case RadiotapStatus::PresentPastLength: return "presence bitmaps run past the radiotap length";
        case RadiotapStatus::FieldPastLength: return "a field runs past the radiotap length";
    }
    return "?";
}

FieldLayout radiotap_field_layout(unsigned bit) {
    constexpr std::size_t n = sizeof(kRadiotapLayouts) / sizeof(kRadiotapLayouts[0]);
    return bit < n ? kRadiotapLayouts[bit] : FieldLayout{};
}

std::optional<std::int64_t> timestamp_unit_ns(std::uint8_t unit) {
    switch (unit) {
        case 0: return 1'000'000;
        case 1: return 1'000;
        case 2:
        case 3: return 1;
        default: return std::nullopt;
    }
}

RadiotapWalker::RadiotapWalker(std::span<const std::uint8_t> frame, RadiotapWalkOptions options)
    : options_(options) {
    done_ = true;
    if (frame.size() < 8) {
        status_ = RadiotapStatus::TooShort;
        return;
    }
    if (frame[0] != 0) {
        status_ = RadiotapStatus::BadVersion;
        return;
    }
    const std::size_t it_len = le16(frame, 2);
    if (it_len < 8) {
        status_ = RadiotapStatus::BadLength;
        return;
    }
    if (frame.size() < it_len) {
        status_ = RadiotapStatus::TooShort;
        return;
    }
    header_ = frame.first(it_len);
    // The fields start after the last presence word (the one without bit 31).
    std::size_t word_at = 4;
    while ((le32(header_, word_at) >> kRtExt) & 1U) {
        word_at += 4;
        if (word_at + 4 > it_len) {
            status_ = RadiotapStatus::PresentPastLength;
            return;
        }
    }
    length_ = it_len;
    at_ = word_at + 4;
    word_ = le32(header_, 4);
    done_ = false;
}

// Moves to the next presence word; bit indices restart at 0 after a namespace switch.
bool RadiotapWalker::next_word() {
    word_offset_ += 4;
    word_ = le32(header_, word_offset_);
    bit_in_word_ = 0;
    bit_base_ = reset_on_ext_ ? 0 : bit_base_ + 32;
    reset_on_ext_ = false;
    return true;
}

// Bits 29 and 30: a namespace switch that takes effect with the next word.
// Returns false when the walk must end (malformed vendor namespace header).
bool RadiotapWalker::step_special(unsigned bit_in_word) {
    // Leaving a vendor namespace: its data ends where its skip_length says.
    if (!in_radiotap_ns_ && ns_data_end_ > at_) at_ = ns_data_end_;
    reset_on_ext_ = true;
    ++ns_index_;
    if (bit_in_word == kRtRadiotapNamespace) {
        ++radiotap_switches_;
        in_radiotap_ns_ = true;
        vendor_ = nullptr;
        return true;
    }
    at_ = align_up(at_, 2);
    if (at_ + 6 > header_.size()) return false;
    const std::size_t skip = le16(header_, at_ + 4);
    ns_data_end_ = at_ + 6 + skip;
    if (ns_data_end_ > header_.size()) return false;
    in_radiotap_ns_ = false;
    vendor_ = nullptr;
    for (const auto& v : options_.vendor_namespaces) {
        if (v.oui[0] == header_[at_] && v.oui[1] == header_[at_ + 1] && v.oui[2] == header_[at_ + 2] &&
            v.sub_namespace == header_[at_ + 3]) {
            vendor_ = &v;
        }
    }
    return true;
}

std::optional<FieldLayout> RadiotapWalker::layout_for(unsigned bit) const {
    if (in_radiotap_ns_) {
        for (const auto& o : options_.overrides) {
            if (o.bit == bit && o.layout.align != 0) return o.layout;
        }
        const FieldLayout l = radiotap_field_layout(bit);
        if (l.align == 0) return std::nullopt;
        return l;
    }
    if (vendor_ == nullptr || bit >= vendor_->fields.size() || vendor_->fields[bit].align == 0) {
        return std::nullopt;
    }
    return vendor_->fields[bit];
}

std::optional<RadiotapField> RadiotapWalker::take(FieldLayout layout) {
    const std::size_t start = align_up(at_, layout.align);
    const std::size_t limit = in_radiotap_ns_ ? header_.size() : ns_data_end_;
    if (start + layout.size > limit) {
        status_ = RadiotapStatus::FieldPastLength;
        done_ = true;
        return std::nullopt;
    }
    RadiotapField f;
    f.bit = bit_base_ + bit_in_word_;
    f.offset = start;
    f.data = header_.subspan(start, layout.size);
    f.in_radiotap_ns = in_radiotap_ns_;
    f.ns_index = ns_index_;
    f.vendor = vendor_;
    at_ = start + layout.size;
    ++bit_in_word_;
    return f;
}

// Bits 29/30. An unknown vendor namespace is handed out whole, then skipped.
std::optional<RadiotapField> RadiotapWalker::switch_namespace(unsigned bit_in_word) {
    if (!step_special(bit_in_word)) {
        status_ = RadiotapStatus::FieldPastLength;
        done_ = true;
        return std::nullopt;
    }
    ++bit_in_word_;
    if (bit_in_word == kRtRadiotapNamespace) return std::nullopt;
    const std::size_t vendor_at = at_;  // step_special left it at the vendor header
    if (vendor_ != nullptr) {
        at_ = vendor_at + 6;  // a known namespace: its fields follow the header
        return std::nullopt;
    }
    RadiotapField f;
    f.bit = kRtVendorNamespace;
    f.offset = vendor_at;
    f.data = header_.subspan(vendor_at, ns_data_end_ - vendor_at);
    f.in_radiotap_ns = false;
    f.ns_index = ns_index_;
    f.is_vendor_blob = true;
    at_ = ns_data_end_;
    return f;
}

std::optional<RadiotapField> RadiotapWalker::next() {
    while (!done_) {
        const unsigned b = bit_in_word_;
        const bool present = ((word_ >> b) & 1U) != 0;
        if (b == kRtExt) {
            if (!present) break;
            next_word();
            continue;
        }
        if (!present) {
            ++bit_in_word_;
            continue;
        }
        if (b == kRtRadiotapNamespace || b == kRtVendorNamespace) {
            if (auto blob = switch_namespace(b)) return blob;
            continue;
        }
        if (!in_radiotap_ns_ && vendor_ == nullptr) {  // inside a skipped vendor namespace
            ++bit_in_word_;
            continue;
        }
        const auto layout = layout_for(bit_base_ + b);
        if (!layout) {
            if (in_radiotap_ns_) {
                unknown_bit_ = bit_base_ + b;  // its size is unknown: nothing after it can be found
                break;
            }
            at_ = ns_data_end_;  // give up on this vendor namespace; its skip_length still holds
            vendor_ = nullptr;
            ++bit_in_word_;
            continue;
        }
        return take(*layout);
    }
    done_ = true;
    return std::nullopt;
}

namespace {

template <class T>
void set_once(std::optional<T>& slot, T value) {
    if (!slot) slot = value;
}

std::int8_t s8(std::uint8_t b) { return static_cast<std::int8_t>(b); }

// Field 22. The value is in the radio's clock; only a known unit gives value_ns.
void decode_timestamp(std::span<const std::uint8_t> d, Radiotap& out) {
    if (out.timestamp_raw) return;
    out.timestamp_raw = le64(d, 0);
    out.timestamp_unit_position = d[10];
    out.timestamp_flags = d[11];
    const auto unit = static_cast<std::uint8_t>(d[10] & 0x0F);
    const auto scale = timestamp_unit_ns(unit);
    const std::uint64_t value = *out.timestamp_raw;
    if (!scale || value > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max() / *scale)) {
        return;  // unknown unit, or a value no int64 ns can hold
    }
    hal::RadiotapTimestamp ts;
    ts.value = value;
    ts.value_ns = static_cast<std::int64_t>(value) * *scale;
    if ((d[11] & kRtTsFlagAccuracy) != 0) ts.accuracy = le16(d, 8);
    ts.unit = unit;
    ts.sampling_position = static_cast<std::uint8_t>(d[10] >> 4);
    ts.counter_32bit = (d[11] & kRtTsFlag32Bit) != 0;
    out.timestamp = ts;
    out.timestamp_unit_linux_ns = unit == 3;
}

void decode_small(unsigned bit, std::span<const std::uint8_t> d, Radiotap& out) {
    switch (bit) {
        case kRtFlags: set_once(out.flags, d[0]); break;
        case kRtRate: set_once(out.rate_500kbps, d[0]); break;
        case kRtFhss: set_once(out.fhss, le16(d, 0)); break;
        case kRtDbmAntSignal: set_once(out.dbm_antsignal, s8(d[0])); break;
        case kRtDbmAntNoise: set_once(out.dbm_antnoise, s8(d[0])); break;
        case kRtLockQuality: set_once(out.lock_quality, le16(d, 0)); break;
        case kRtTxAttenuation: set_once(out.tx_attenuation, le16(d, 0)); break;
        case kRtDbTxAttenuation: set_once(out.db_tx_attenuation, le16(d, 0)); break;
        case kRtDbmTxPower: set_once(out.dbm_tx_power, s8(d[0])); break;
        case kRtAntenna: set_once(out.antenna, d[0]); break;
        case kRtDbAntSignal: set_once(out.db_antsignal, d[0]); break;
        case kRtDbAntNoise: set_once(out.db_antnoise, d[0]); break;
        case kRtRxFlags: set_once(out.rx_flags, le16(d, 0)); break;
        case kRtTxFlags: set_once(out.tx_flags, le16(d, 0)); break;
        case kRtRtsRetries: set_once(out.rts_retries, d[0]); break;
        case kRtDataRetries: set_once(out.data_retries, d[0]); break;
        default: break;
    }
}

void decode_field(const RadiotapField& f, Radiotap& out) {
    const auto d = f.data;
    switch (f.bit) {
        case kRtTsft: set_once(out.tsft_us, le64(d, 0)); break;
        case kRtChannel:
            if (!out.channel_freq_mhz) {
                out.channel_freq_mhz = le16(d, 0);
                out.channel_flags = le16(d, 2);
            }
            break;
        case kRtMcs: set_once(out.mcs, RadiotapMcs{d[0], d[1], d[2]}); break;
        case kRtAmpdu: set_once(out.ampdu, RadiotapAmpdu{le32(d, 0), le16(d, 4), d[6]}); break;
        case kRtVht:
            set_once(out.vht, RadiotapVht{le16(d, 0), d[2], d[3], {d[4], d[5], d[6], d[7]}, d[8], d[9],
                                          le16(d, 10)});
            break;
        case kRtTimestamp: decode_timestamp(d, out); break;
        default: decode_small(f.bit, d, out); break;
    }
}

}  // namespace

RadiotapResult decode_radiotap(std::span<const std::uint8_t> frame) {
    RadiotapResult r;
    RadiotapWalker walker(frame);
    while (const auto f = walker.next()) {
        if (f->is_vendor_blob) ++r.header.vendor_namespaces;
        else if (f->in_radiotap_ns) decode_field(*f, r.header);
    }
    r.status = walker.status();
    r.header.length = walker.length();
    r.header.stopped_at_unknown_bit = walker.stopped_at_unknown();
    r.header.extra_radiotap_namespaces = walker.radiotap_namespace_switches();
    return r;
}

}  // namespace seampos::drivers::wifi
