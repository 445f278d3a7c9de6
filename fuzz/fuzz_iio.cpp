// IIO layout text + buffer bytes. Input: "path=value" lines (the sysfs description,
// e.g. "scan_elements/in_accel_x_type=le:s16/16>>0"), a NUL byte, then the raw buffer.
// Checks: no crash; every decoded type formats back to itself; each complete scan is
// either decoded or counted bad and the tail counted truncated; chunked reading
// gives the same samples as one buffer.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <span>
#include <string>
#include <string_view>

#include "drivers/imu/iio_decode.hpp"

namespace iio = seampos::drivers::imu;

namespace {

iio::IioFiles parse_files(std::string_view text) {
    iio::IioFiles files;
    while (!text.empty()) {
        const auto nl = text.find('\n');
        const std::string_view line = text.substr(0, nl);
        text = nl == std::string_view::npos ? std::string_view() : text.substr(nl + 1);
        const auto eq = line.find('=');
        if (eq == std::string_view::npos) continue;
        files[std::string(line.substr(0, eq))] = std::string(line.substr(eq + 1)) + "\n";
        if (const auto t = iio::parse_scan_type(line.substr(eq + 1))) {
            const auto again = iio::parse_scan_type(iio::format_scan_type(*t));
            if (!again || !(*again == *t)) std::abort();
        }
    }
    return files;
}

bool same(double a, double b) { return (a != a && b != b) || a == b; }  // NaN-aware

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    const auto* nul = static_cast<const std::uint8_t*>(std::memchr(data, 0, size));
    const std::size_t text_len = nul == nullptr ? size : static_cast<std::size_t>(nul - data);
    const auto files = parse_files(std::string_view(reinterpret_cast<const char*>(data), text_len));
    const auto result = iio::parse_iio_layout(files);
    if (!result.layout) {
        if (result.error.empty()) std::abort();
        return 0;
    }
    const auto& layout = *result.layout;
    if (layout.scan_bytes == 0 || layout.scan_bytes > iio::kMaxScanBytes) std::abort();
    for (const auto& ch : layout.channels) {
        if (ch.byte_offset + iio::storage_bytes(ch.type) > layout.scan_bytes) std::abort();
    }
    const std::span<const std::uint8_t> buffer(data + text_len, size - text_len);
    iio::IioDecodeStats stats;
    const auto whole = iio::decode_buffer(layout, buffer, "fuzz", stats);
    if (stats.scans + stats.bad_scans != buffer.size() / layout.scan_bytes) std::abort();
    if (stats.truncated_bytes != buffer.size() % layout.scan_bytes || whole.size() != stats.scans) std::abort();
    iio::IioScanReader reader(layout, "fuzz");
    std::size_t k = 0;
    for (std::size_t at = 0; at < buffer.size(); at += 5) {
        for (const auto& s : reader.feed(buffer.subspan(at, std::min<std::size_t>(5, buffer.size() - at)))) {
            if (k >= whole.size() || s.t != whole[k].t || !same(s.accel_mps2[0], whole[k].accel_mps2[0])) std::abort();
            ++k;
        }
    }
    if (k != whole.size()) std::abort();
    return 0;
}
