#include "drivers/imu/iio_decode.hpp"

#include <charconv>
#include <cmath>
#include <limits>

#include "drivers/common/le_bytes.hpp"

namespace seampos::drivers::imu {

namespace {

// Reads a decimal unsigned number at the front of `s`, consuming it.
bool take_uint(std::string_view& s, unsigned& out) {
    if (s.empty() || s.front() < '0' || s.front() > '9') return false;
    const auto r = std::from_chars(s.data(), s.data() + s.size(), out);
    if (r.ec != std::errc{}) return false;
    s.remove_prefix(static_cast<std::size_t>(r.ptr - s.data()));
    return true;
}

bool take(std::string_view& s, std::string_view prefix) {
    if (!s.starts_with(prefix)) return false;
    s.remove_prefix(prefix.size());
    return true;
}

bool decodable(const IioScanType& t) {
    const bool storage_ok = t.storage_bits == 8 || t.storage_bits == 16 || t.storage_bits == 32 ||
                            t.storage_bits == 64;
    return storage_ok && t.real_bits >= 1 && t.real_bits + t.shift <= t.storage_bits && t.repeat >= 1 &&
           t.repeat <= 64;
}

std::uint64_t load_unsigned(const std::uint8_t* p, std::size_t n, bool big_endian) {
    const std::span<const std::uint8_t> bytes(p, n);
    return big_endian ? be_bytes(bytes, 0, n) : le_bytes(bytes, 0, n);
}

void store_unsigned(std::uint8_t* p, std::size_t n, bool big_endian, std::uint64_t v) {
    for (std::size_t i = 0; i < n; ++i) {
        const std::size_t byte = big_endian ? n - 1 - i : i;
        p[byte] = static_cast<std::uint8_t>(v & 0xFFU);
        v >>= 8;
    }
}

std::uint64_t mask_of(unsigned bits) { return bits >= 64 ? ~0ULL : (1ULL << bits) - 1ULL; }

}  // namespace

std::optional<IioScanType> parse_scan_type(std::string_view s) {
    if (!s.empty() && s.back() == '\n') s.remove_suffix(1);
    IioScanType t;
    if (take(s, "be:")) {
        t.big_endian = true;
    } else if (!take(s, "le:")) {
        return std::nullopt;
    }
    if (take(s, "s")) {
        t.is_signed = true;
    } else if (!take(s, "u")) {
        return std::nullopt;
    }
    if (!take_uint(s, t.real_bits) || !take(s, "/") || !take_uint(s, t.storage_bits)) return std::nullopt;
    if (take(s, "X") && !take_uint(s, t.repeat)) return std::nullopt;
    if (!take(s, ">>") || !take_uint(s, t.shift) || !s.empty()) return std::nullopt;
    if (!decodable(t)) return std::nullopt;
    return t;
}

std::string format_scan_type(const IioScanType& t) {
    std::string s = t.big_endian ? "be:" : "le:";
    s += t.is_signed ? 's' : 'u';
    // Appended piece by piece: GCC 12 at -O2/-O3 reports a false -Wrestrict on
    // `"literal" + std::string` (a packager's Release build without a preset).
    s += std::to_string(t.real_bits);
    s += '/';
    s += std::to_string(t.storage_bits);
    if (t.repeat > 1) {
        s += 'X';
        s += std::to_string(t.repeat);
    }
    s += ">>";
    s += std::to_string(t.shift);
    return s;
}

std::size_t storage_bytes(const IioScanType& t) {
    return static_cast<std::size_t>(t.storage_bits / 8) * (t.repeat > 1 ? t.repeat : 1U);
}

std::int64_t raw_value(const IioChannel& ch, std::span<const std::uint8_t> scan, unsigned element) {
    const std::size_t n = ch.type.storage_bits / 8;
    const std::size_t at = ch.byte_offset + n * element;
    if (element >= ch.type.repeat || at + n > scan.size()) return 0;
    std::uint64_t v = load_unsigned(scan.data() + at, n, ch.type.big_endian);
    v = (v >> ch.type.shift) & mask_of(ch.type.real_bits);
    if (ch.type.is_signed && ch.type.real_bits < 64 && (v >> (ch.type.real_bits - 1)) != 0) {
        v |= ~mask_of(ch.type.real_bits);  // sign-extend
    }
    return static_cast<std::int64_t>(v);
}

void put_raw_value(const IioChannel& ch, std::int64_t raw, std::span<std::uint8_t> scan) {
    const std::size_t n = ch.type.storage_bits / 8;
    if (ch.byte_offset + n > scan.size()) return;
    const std::uint64_t bits = (static_cast<std::uint64_t>(raw) & mask_of(ch.type.real_bits)) << ch.type.shift;
    store_unsigned(scan.data() + ch.byte_offset, n, ch.type.big_endian, bits);
}

hal::ImuSample decode_scan(const IioLayout& layout, std::span<const std::uint8_t> scan,
                           const std::string& device) {
    constexpr double nan = std::numeric_limits<double>::quiet_NaN();
    hal::ImuSample s{device, hal::mono_from_ns(0), {nan, nan, nan}, {nan, nan, nan}};
    for (const auto& ch : layout.channels) {
        const std::int64_t raw = raw_value(ch, scan);
        const double si = (static_cast<double>(raw) + ch.offset) * ch.scale;
        if (ch.kind == ChannelKind::Timestamp) {
            s.t = hal::mono_from_ns(raw);
        } else if (ch.kind == ChannelKind::Accel && ch.axis >= 0) {
            s.accel_mps2[static_cast<std::size_t>(ch.axis)] = si;
        } else if (ch.kind == ChannelKind::AnglVel && ch.axis >= 0) {
            s.gyro_radps[static_cast<std::size_t>(ch.axis)] = si;
        }
    }
    return s;
}

std::vector<hal::ImuSample> decode_buffer(const IioLayout& layout, std::span<const std::uint8_t> bytes,
                                          const std::string& device, IioDecodeStats& stats) {
    IioScanReader reader(layout, device);
    auto out = reader.feed(bytes);
    reader.finish();
    stats.scans += reader.stats().scans;
    stats.bad_scans += reader.stats().bad_scans;
    stats.truncated_bytes += reader.stats().truncated_bytes;
    return out;
}

IioScanReader::IioScanReader(IioLayout layout, std::string device)
    : layout_(std::move(layout)), device_(std::move(device)) {}

bool IioScanReader::accept(std::span<const std::uint8_t> scan, std::vector<hal::ImuSample>& out) {
    hal::ImuSample s = decode_scan(layout_, scan, device_);
    const std::int64_t t_ns = hal::to_ns(s.t);
    // The engine integrates over time differences; a repeated or backwards stamp
    // (a reset device, a corrupted scan) would give a zero or negative step.
    if (last_t_ns_ && t_ns <= *last_t_ns_) {
        ++stats_.bad_scans;
        return false;
    }
    last_t_ns_ = t_ns;
    ++stats_.scans;
    out.push_back(std::move(s));
    return true;
}

std::vector<hal::ImuSample> IioScanReader::feed(std::span<const std::uint8_t> bytes) {
    std::vector<hal::ImuSample> out;
    const std::size_t n = layout_.scan_bytes;
    if (n == 0) {
        stats_.truncated_bytes += bytes.size();
        return out;
    }
    if (!partial_.empty()) {
        const std::size_t need = std::min(n - partial_.size(), bytes.size());
        partial_.insert(partial_.end(), bytes.begin(), bytes.begin() + static_cast<std::ptrdiff_t>(need));
        bytes = bytes.subspan(need);
        if (partial_.size() < n) return out;
        accept(partial_, out);
        partial_.clear();
    }
    out.reserve(out.size() + bytes.size() / n);
    while (bytes.size() >= n) {
        accept(bytes.first(n), out);
        bytes = bytes.subspan(n);
    }
    partial_.assign(bytes.begin(), bytes.end());
    return out;
}

void IioScanReader::finish() {
    stats_.truncated_bytes += partial_.size();
    partial_.clear();
}

}  // namespace seampos::drivers::imu
