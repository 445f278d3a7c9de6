// The recorder tap. Records are buffered in memory and appended with write(2) on
// flush(), so a killed daemon loses at most the unflushed buffer and every file
// holds whole records only.
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include <spdlog/spdlog.h>

#include "drivers/replay/recording.hpp"

namespace seampos::drivers::replay {

namespace fs = std::filesystem;

RecordingWriter::RecordingWriter(fs::path dir, std::string created_by) : dir_(std::move(dir)) {
    std::error_code ec;
    fs::create_directories(dir_, ec);
    if (ec) throw RecordingError(dir_.string() + ": cannot create folder: " + ec.message());
    if (fs::exists(dir_ / kManifestFile)) {
        // Appending to an older recording would mix two sessions' clocks in one file.
        throw RecordingError((dir_ / kManifestFile).string() +
                             ": already holds a recording; choose a new folder");
    }
    manifest_.created_by = std::move(created_by);
    save_manifest();
}

RecordingWriter::~RecordingWriter() {
    try {
        flush();
    } catch (...) {  // a destructor must not throw; flush() already logged the cause
    }
    for (auto& [key, file] : files_) {
        if (file.fd >= 0) ::close(file.fd);
    }
}

void RecordingWriter::save_manifest() {
    write_manifest(dir_, manifest_);
}

void RecordingWriter::add_device(const std::string& device_id) {
    if (manifest_.find_device(device_id) != nullptr) return;
    if (!is_valid_device_id(device_id)) {
        throw RecordingError(dir_.string() + ": device id \"" + device_id +
                             "\" cannot name a folder (use letters, digits, '_', '-', '.')");
    }
    DeviceEntry d;
    d.id = device_id;
    manifest_.devices.push_back(std::move(d));
    save_manifest();
}

void RecordingWriter::set_origin(const GeoOrigin& origin) {
    manifest_.origin = origin;
    save_manifest();
}

void RecordingWriter::set_nmea_initial_date(const std::string& device_id,
                                            std::chrono::year_month_day date) {
    add_device(device_id);
    manifest_.find_device(device_id)->nmea_initial_date = date;
    save_manifest();
}

void RecordingWriter::set_truth_file(const std::string& file_name) {
    manifest_.truth = file_name;
    save_manifest();
}

RecordingWriter::OpenFile& RecordingWriter::file_for(const std::string& device,
                                                      std::string_view stream) {
    const std::string key = device + "/" + std::string(stream);
    auto it = files_.find(key);
    if (it != files_.end()) return it->second;
    add_device(device);
    const fs::path folder = dir_ / device;
    std::error_code ec;
    fs::create_directories(folder, ec);
    if (ec) throw RecordingError(folder.string() + ": cannot create folder: " + ec.message());
    const fs::path path = folder / std::string(stream);
    const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
    if (fd < 0) throw RecordingError(path.string() + ": cannot open: " + std::strerror(errno));
    OpenFile& file = files_[key];
    file.fd = fd;
    if (stream == kPpsFile) {
        file.buffer.append(kPpsHeader);
        file.buffer += '\n';
    }
    DeviceEntry* entry = manifest_.find_device(device);
    if (!entry->has_stream(stream)) {
        entry->streams.emplace_back(stream);
        save_manifest();
    }
    return file;
}

void RecordingWriter::on_raw(std::string_view device, std::string_view stream, hal::MonoTime t_rx,
                             std::span<const char> bytes) {
    const std::string_view text(bytes.data(), bytes.size());
    std::optional<std::string> record;
    if (stream == kNmeaFile) {
        record = format_nmea_record(t_rx, text);
    } else if (stream == kPpsFile && text.find('\n') == std::string_view::npos) {
        record = std::string(text) + "\n";
    }
    if (!record) {
        ++counters_.dropped;
        return;
    }
    OpenFile* file = nullptr;
    try {
        file = &file_for(std::string(device), stream);
    } catch (const RecordingError& e) {
        // The tap runs inside a driver's read path: log and count, never unwind into it.
        ++counters_.write_errors;
        spdlog::error("{}", e.what());
        return;
    }
    file->buffer += *record;
    ++counters_.records;
    if (file->buffer.size() >= kFlushBytes) flush_file(*file);
}

void RecordingWriter::flush_file(OpenFile& file) {
    std::size_t done = 0;
    while (done < file.buffer.size()) {
        const ssize_t n = ::write(file.fd, file.buffer.data() + done, file.buffer.size() - done);
        if (n < 0 && errno == EINTR) continue;
        if (n <= 0) {
            ++counters_.write_errors;
            spdlog::error("recording {}: write failed: {}; {} bytes lost", dir_.string(),
                          std::strerror(errno), file.buffer.size() - done);
            break;
        }
        done += static_cast<std::size_t>(n);
        counters_.bytes += static_cast<std::uint64_t>(n);
    }
    // Dropped even after an error: a full disk must not grow the daemon's memory.
    file.buffer.clear();
}

void RecordingWriter::flush() {
    for (auto& [key, file] : files_) {
        if (!file.buffer.empty()) flush_file(file);
    }
}

}  // namespace seampos::drivers::replay
