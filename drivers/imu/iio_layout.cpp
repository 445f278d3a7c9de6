// parse_iio_layout: the scan layout from the sysfs description (iio_decode.hpp).
#include <algorithm>
#include <charconv>
#include <cmath>

#include "drivers/imu/iio_decode.hpp"

namespace seampos::drivers::imu {

namespace {

constexpr std::string_view kScanDir = "scan_elements/";

std::string_view trim(std::string_view s) {
    while (!s.empty() && (s.front() == ' ' || s.front() == '\t' || s.front() == '\n' || s.front() == '\r')) {
        s.remove_prefix(1);
    }
    while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\n' || s.back() == '\r')) {
        s.remove_suffix(1);
    }
    return s;
}

const std::string* find(const IioFiles& files, std::string_view key) {
    const auto it = files.find(key);
    return it == files.end() ? nullptr : &it->second;
}

template <class T>
std::optional<T> number(std::string_view s) {
    s = trim(s);
    T v{};
    if (s.empty()) return std::nullopt;
    const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
    if (r.ec != std::errc{} || r.ptr != s.data() + s.size()) return std::nullopt;
    if constexpr (std::is_floating_point_v<T>) {
        if (!std::isfinite(v)) return std::nullopt;
    }
    return v;
}

// "accel_x" -> (Accel, 0, "accel"); "timestamp" -> (Timestamp, -1, "timestamp").
void classify(IioChannel& ch, std::string& type_name) {
    type_name = ch.name;
    const auto us = ch.name.rfind('_');
    if (us != std::string::npos && us + 2 == ch.name.size()) {
        const char a = ch.name.back();
        if (a >= 'x' && a <= 'z') {
            ch.axis = a - 'x';
            type_name = ch.name.substr(0, us);
        }
    }
    if (ch.name == "timestamp") {
        ch.kind = ChannelKind::Timestamp;
    } else if (type_name == "accel" && ch.axis >= 0) {
        ch.kind = ChannelKind::Accel;
    } else if (type_name == "anglvel" && ch.axis >= 0) {
        ch.kind = ChannelKind::AnglVel;
    }
}

// Per-channel attribute first, then the one shared by the channel type (sysfs-bus-iio).
const std::string* attribute(const IioFiles& files, const IioChannel& ch, const std::string& type_name,
                             std::string_view attr) {
    if (const auto* v = find(files, "in_" + ch.name + "_" + std::string(attr))) return v;
    return find(files, "in_" + type_name + "_" + std::string(attr));
}

// One enabled channel's index, type, scale and offset; the error text when unusable.
std::string read_channel(const IioFiles& files, IioChannel& ch) {
    const std::string base = std::string(kScanDir) + "in_" + ch.name;
    const auto* index = find(files, base + "_index");
    const auto* type = find(files, base + "_type");
    if (index == nullptr || type == nullptr) return ch.name + ": enabled but no _index or _type";
    const auto idx = number<unsigned>(*index);
    if (!idx) return ch.name + ": bad index '" + std::string(trim(*index)) + "'";
    const auto t = parse_scan_type(trim(*type));
    if (!t) return ch.name + ": bad type '" + std::string(trim(*type)) + "'";
    ch.index = *idx;
    ch.type = *t;
    std::string type_name;
    classify(ch, type_name);
    if (ch.kind == ChannelKind::Timestamp) {
        if (t->storage_bits != 64 || t->repeat != 1) return "timestamp: needs 64-bit storage, got " + format_scan_type(*t);
        return {};
    }
    if (const auto* s = attribute(files, ch, type_name, "scale")) {
        const auto v = number<double>(*s);
        if (!v) return ch.name + ": bad scale '" + std::string(trim(*s)) + "'";
        ch.scale = *v;
    } else if (ch.kind != ChannelKind::Other) {
        return ch.name + ": no scale (in_" + ch.name + "_scale or in_" + type_name + "_scale)";
    }
    if (const auto* o = attribute(files, ch, type_name, "offset")) {
        const auto v = number<double>(*o);
        if (!v) return ch.name + ": bad offset '" + std::string(trim(*o)) + "'";
        ch.offset = *v;
    }
    return {};
}

// Enabled channels, from every scan_elements/in_<name>_en that reads 1.
std::string enabled_channels(const IioFiles& files, std::vector<IioChannel>& out) {
    for (auto it = files.lower_bound(kScanDir); it != files.end() && it->first.starts_with(kScanDir); ++it) {
        std::string_view key = std::string_view(it->first).substr(kScanDir.size());
        if (!key.starts_with("in_") || !key.ends_with("_en")) continue;
        const auto en = number<int>(it->second);
        if (!en || (*en != 0 && *en != 1)) return std::string(key) + ": bad value";
        if (*en == 0) continue;
        IioChannel ch;
        ch.name = std::string(key.substr(3, key.size() - 6));
        if (ch.name.empty()) return std::string(key) + ": empty channel name";
        if (auto err = read_channel(files, ch); !err.empty()) return err;
        out.push_back(std::move(ch));
    }
    return {};
}

// The kernel's ALIGN(x, a) = (x + a - 1) & ~(a - 1); for the power-of-two sizes every
// real element has this is natural alignment, and for the rest it gives what the kernel gives.
std::size_t kernel_align(std::size_t x, std::size_t a) { return (x + a - 1) & ~(a - 1); }

// Orders channels as iio_compute_scan_bytes walks them and assigns byte offsets.
std::string place(IioLayout& layout) {
    auto& chs = layout.channels;
    std::stable_sort(chs.begin(), chs.end(), [](const IioChannel& a, const IioChannel& b) {
        const bool ta = a.kind == ChannelKind::Timestamp;
        const bool tb = b.kind == ChannelKind::Timestamp;
        return ta != tb ? tb : a.index < b.index;  // the timestamp is always placed last
    });
    std::size_t bytes = 0;
    std::size_t largest = 1;
    for (std::size_t i = 0; i < chs.size(); ++i) {
        if (i > 0 && chs[i].index == chs[i - 1].index) return "channels " + chs[i - 1].name + " and " + chs[i].name + " share index " + std::to_string(chs[i].index);
        const std::size_t len = storage_bytes(chs[i].type);
        bytes = kernel_align(bytes, len);
        chs[i].byte_offset = bytes;
        bytes += len;
        largest = std::max(largest, len);
    }
    layout.scan_bytes = kernel_align(bytes, largest);
    if (layout.scan_bytes > kMaxScanBytes) return "scan of " + std::to_string(layout.scan_bytes) + " bytes is too large";
    return {};
}

std::string check_clock(const IioFiles& files) {
    // Without the file (kernels before 4.10) the clock is CLOCK_REALTIME, which jumps.
    const auto* clock = find(files, "current_timestamp_clock");
    const std::string_view name = clock == nullptr ? std::string_view("realtime") : trim(*clock);
    if (name != "monotonic") {
        return "timestamps are on clock '" + std::string(name) + "', need 'monotonic' (current_timestamp_clock)";
    }
    return {};
}

}  // namespace

IioLayoutResult parse_iio_layout(const IioFiles& files) {
    IioLayout layout;
    if (const auto* n = find(files, "name")) layout.device_name = std::string(trim(*n));
    for (const char* key : {"sampling_frequency", "in_accel_sampling_frequency", "in_anglvel_sampling_frequency"}) {
        if (const auto* f = find(files, key)) {
            layout.sampling_frequency_hz = number<double>(*f);
            if (layout.sampling_frequency_hz) break;
        }
    }
    if (auto err = check_clock(files); !err.empty()) return {std::nullopt, err};
    if (auto err = enabled_channels(files, layout.channels); !err.empty()) return {std::nullopt, err};
    const bool has_ts = std::any_of(layout.channels.begin(), layout.channels.end(),
                                    [](const IioChannel& c) { return c.kind == ChannelKind::Timestamp; });
    if (!has_ts) return {std::nullopt, "no enabled timestamp channel (scan_elements/in_timestamp_en)"};
    if (auto err = place(layout); !err.empty()) return {std::nullopt, err};
    return {std::move(layout), {}};
}

}  // namespace seampos::drivers::imu
