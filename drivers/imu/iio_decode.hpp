// IIO buffer decoding: the scan layout a Linux IIO device describes in sysfs
// (scan_elements/in_<ch>_{en,index,type}, in_<type>_scale, ...) and the raw scans
// read from /dev/iio:deviceN, turned into hal::ImuSample. Pure functions: the
// sysfs files arrive as a map of text, the buffer as bytes, so a live device and a
// recorded iio/ folder (docs/iio.md) run the same code. Bad input is rejected with a
// reason (layout) or dropped and counted (scans); nothing here throws or crashes.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "hal/measurement.hpp"

namespace seampos::drivers::imu {

// One scan element's storage, as sysfs prints it: "[be|le]:[s|u]bits/storagebits[Xrepeat]>>shift"
// (Documentation/ABI/testing/sysfs-bus-iio, in_voltageY_type).
struct IioScanType {
    bool big_endian = false;
    bool is_signed = false;
    unsigned real_bits = 0;
    unsigned storage_bits = 0;
    unsigned repeat = 1;  // 1 when the type has no "X<repeat>"
    unsigned shift = 0;
    bool operator==(const IioScanType&) const = default;
};

// Parses a type string; one trailing LF (as sysfs gives it) is accepted. nullopt when the
// text does not match the grammar or is not decodable (storage not 8/16/32/64 bits,
// real bits 0 or bits + shift beyond storage, repeat 0 or above 64).
std::optional<IioScanType> parse_scan_type(std::string_view text);
// The kernel's text for a type, without LF ("le:s16/16>>0"; "X<n>" only when repeat > 1).
std::string format_scan_type(const IioScanType& type);
// Bytes one element takes in a scan: storage_bits / 8 times repeat (iio_storage_bytes_for_si).
std::size_t storage_bytes(const IioScanType& type);

enum class ChannelKind : std::uint8_t { Accel, AnglVel, Timestamp, Other };

// An enabled channel of the scan, with where its bytes sit and how to convert them.
struct IioChannel {
    std::string name;  // sysfs name without "in_" and the attribute: "accel_x", "timestamp"
    ChannelKind kind = ChannelKind::Other;
    int axis = -1;     // 0, 1, 2 for _x, _y, _z of Accel / AnglVel
    unsigned index = 0;
    IioScanType type;
    double scale = 1.0;   // SI value = (raw + offset) * scale
    double offset = 0.0;
    std::size_t byte_offset = 0;
};

struct IioLayout {
    std::string device_name;               // the "name" file, trimmed
    std::optional<double> sampling_frequency_hz;
    std::vector<IioChannel> channels;      // enabled channels in scan order, timestamp last
    std::size_t scan_bytes = 0;            // one scan, padded as the kernel pads it
};

// The files of an IIO device description by path relative to the device folder
// ("name", "in_accel_scale", "scan_elements/in_accel_x_en"), with their contents as read.
using IioFiles = std::map<std::string, std::string, std::less<>>;

struct IioLayoutResult {
    std::optional<IioLayout> layout;
    std::string error;  // why there is no layout
};

// The largest scan accepted; a real IMU scan is a few dozen bytes.
inline constexpr std::size_t kMaxScanBytes = 1024;

// Builds the scan layout: enabled channels ordered by index, then the timestamp, each
// placed at the kernel's alignment (iio_compute_scan_bytes). Requires an enabled
// timestamp channel of 64-bit storage on CLOCK_MONOTONIC (current_timestamp_clock),
// a scale for every accel/anglvel channel, distinct indices and decodable types.
IioLayoutResult parse_iio_layout(const IioFiles& files);

struct IioDecodeStats {
    std::uint64_t scans = 0;            // decoded into samples
    std::uint64_t bad_scans = 0;        // whole scans dropped (timestamp not increasing)
    std::uint64_t truncated_bytes = 0;  // trailing bytes of an incomplete scan
};

// The raw integer of element `element` (< repeat) of a channel in one scan: shifted,
// masked to real_bits and sign-extended. `scan` must hold layout.scan_bytes bytes.
std::int64_t raw_value(const IioChannel& channel, std::span<const std::uint8_t> scan,
                       unsigned element = 0);
// Writes `raw` into a scan at the channel's place (the inverse of raw_value, for writers).
void put_raw_value(const IioChannel& channel, std::int64_t raw, std::span<std::uint8_t> scan);

// Decodes one complete scan (no ordering check). Channels the device lacks stay NaN.
hal::ImuSample decode_scan(const IioLayout& layout, std::span<const std::uint8_t> scan,
                           const std::string& device);

// Decodes every complete scan in `bytes`; scans whose timestamp does not increase on
// the previous good one are dropped, a trailing partial scan is counted, both in stats.
std::vector<hal::ImuSample> decode_buffer(const IioLayout& layout, std::span<const std::uint8_t> bytes,
                                          const std::string& device, IioDecodeStats& stats);

// Incremental form for a live device or a replay fed in read() chunks: keeps a partial
// scan between feeds and the last timestamp for the ordering check.
class IioScanReader {
public:
    IioScanReader(IioLayout layout, std::string device);
    std::vector<hal::ImuSample> feed(std::span<const std::uint8_t> bytes);
    // Counts a left-over partial scan as truncated and forgets it.
    void finish();
    const IioDecodeStats& stats() const { return stats_; }
    const IioLayout& layout() const { return layout_; }

private:
    bool accept(std::span<const std::uint8_t> scan, std::vector<hal::ImuSample>& out);
    IioLayout layout_;
    std::string device_;
    std::vector<std::uint8_t> partial_;
    std::optional<std::int64_t> last_t_ns_;
    IioDecodeStats stats_;
};

}  // namespace seampos::drivers::imu
