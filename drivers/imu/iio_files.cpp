#include "drivers/imu/iio_files.hpp"
#include "drivers/common/parse_number.hpp"

#include <charconv>
#include <fstream>
#include <stdexcept>
#include <system_error>

namespace seampos::drivers::imu {

namespace {

constexpr std::uintmax_t kMaxAttributeBytes = 4096;  // sysfs attributes are one page at most

void read_level(const std::filesystem::path& dir, const std::string& prefix, IioFiles& out) {
    std::error_code ec;
    std::filesystem::directory_iterator it(dir, ec);
    if (ec) throw std::runtime_error(dir.string() + ": " + ec.message());
    for (const auto& entry : it) {
        const std::string name = entry.path().filename().string();
        if (prefix.empty() && (name == kIioBufferFile || name == kIioReadsFile)) continue;
        if (!entry.is_regular_file(ec) || entry.file_size(ec) > kMaxAttributeBytes) continue;
        // sysfs reports 4096 bytes for every attribute; read up to that and keep what came.
        std::string text(static_cast<std::size_t>(kMaxAttributeBytes), '\0');
        std::ifstream in(entry.path(), std::ios::binary);
        in.read(text.data(), static_cast<std::streamsize>(text.size()));
        text.resize(static_cast<std::size_t>(in.gcount()));
        out[prefix + name] = std::move(text);
    }
}

}  // namespace

IioFiles read_iio_files(const std::filesystem::path& dir) {
    IioFiles files;
    read_level(dir, "", files);
    if (std::filesystem::is_directory(dir / "scan_elements")) read_level(dir / "scan_elements", "scan_elements/", files);
    return files;
}

std::string format_iio_read(const IioRead& read) {
    return std::to_string(read.t_read_ns) + "," + std::to_string(read.bytes);
}

std::optional<IioRead> parse_iio_read(std::string_view row) {
    if (!row.empty() && row.back() == '\r') row.remove_suffix(1);
    const auto comma = row.find(',');
    if (comma == std::string_view::npos) return std::nullopt;
    IioRead r;
    if (!parse_whole(row.substr(0, comma), r.t_read_ns) || !parse_whole(row.substr(comma + 1), r.bytes)) {
        return std::nullopt;
    }
    return r;
}

}  // namespace seampos::drivers::imu
