// A recorded iio/ folder (docs/iio.md): the device's sysfs description copied as
// text files, the raw buffer bytes, and the index of the read() calls that gave them.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "drivers/imu/iio_decode.hpp"

namespace seampos::drivers::imu {

inline constexpr std::string_view kIioStream = "iio";                // manifest stream name
inline constexpr std::string_view kIioBufferFile = "buffer.bin";     // bytes read from /dev/iio:deviceN
inline constexpr std::string_view kIioReadsFile = "buffer_reads.csv";
inline constexpr std::string_view kIioReadsHeader = "t_read_ns,bytes";

// Reads the description files of an iio/ folder (top level and scan_elements/, each at
// most 4 KiB; the buffer and the reads index are not description files) into IioFiles.
// Throws std::runtime_error when the folder cannot be listed.
IioFiles read_iio_files(const std::filesystem::path& dir);

// One row of buffer_reads.csv: a read() that returned `bytes` bytes at t_read_ns
// (device CLOCK_MONOTONIC).
struct IioRead {
    std::int64_t t_read_ns = 0;
    std::uint64_t bytes = 0;
    bool operator==(const IioRead&) const = default;
};
std::string format_iio_read(const IioRead& read);  // "t_read_ns,bytes", no LF
std::optional<IioRead> parse_iio_read(std::string_view row);  // a trailing CR is accepted

}  // namespace seampos::drivers::imu
