// The recorder tap. Records are buffered in memory and appended with write(2) on
// flush(), so a killed daemon loses at most the unflushed buffer and every file
// holds whole records only. Line streams (gnss.nmea, pps.csv) and pcap streams
// (wifi.pcap, ftm.pcap) share the buffering; only the record framing differs.
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include <spdlog/spdlog.h>

#include "drivers/replay/recording.hpp"
#include "drivers/wifi/nl80211_pcap.hpp"
#include "drivers/wifi/pcap_file.hpp"

namespace seampos::drivers::replay {

namespace fs = std::filesystem;

namespace {

// Host byte order throughout: the magic tells a reader which order the file uses.
template <class T>
void put(std::string& out, T v) {
    char b[sizeof(T)];
    std::memcpy(b, &v, sizeof(T));
    out.append(b, sizeof(T));
}

std::optional<std::uint32_t> pcap_linktype(std::string_view stream) {
    if (stream == kWifiPcapStream) return static_cast<std::uint32_t>(wifi::kLinkTypeRadiotap);
    if (stream == kFtmPcapStream) return static_cast<std::uint32_t>(wifi::nl80211::kLinktypeNetlink);
    return std::nullopt;
}

// One netlink message exactly: its nlmsg_len covers the bytes (up to the 4-byte
// alignment padding). A tap handing over a whole recv() batch is refused, since a
// reader takes each record as one message.
bool is_one_netlink_message(std::span<const char> bytes) {
    constexpr std::size_t kNlmsghdrBytes = 16;
    if (bytes.size() < kNlmsghdrBytes) return false;
    std::uint32_t len = 0;
    std::memcpy(&len, bytes.data(), sizeof len);
    const std::size_t aligned = (static_cast<std::size_t>(len) + 3u) & ~std::size_t{3};
    return len >= kNlmsghdrBytes && len <= bytes.size() && bytes.size() <= aligned;
}

}  // namespace

std::string pcap_file_header(std::uint32_t linktype) {
    std::string h;
    put<std::uint32_t>(h, kPcapMagicNs);
    put<std::uint16_t>(h, 2);  // version 2.4
    put<std::uint16_t>(h, 4);
    put<std::int32_t>(h, 0);   // thiszone: record times are not local time
    put<std::uint32_t>(h, 0);  // sigfigs
    put<std::uint32_t>(h, kPcapSnapLen);
    put<std::uint32_t>(h, linktype);
    return h;
}

std::optional<std::string> pcap_record(hal::MonoTime t_rx, std::span<const std::uint8_t> packet) {
    const std::int64_t t_ns = hal::to_ns(t_rx);
    // The header's seconds field is unsigned 32-bit.
    constexpr std::int64_t kMaxSeconds = 0xffffffffLL;
    if (t_ns < 0 || t_ns / hal::kNsPerSecond > kMaxSeconds) return std::nullopt;
    if (packet.empty() || packet.size() > kPcapSnapLen) return std::nullopt;
    std::string r;
    r.reserve(kPcapRecordHeaderBytes + packet.size());
    put<std::uint32_t>(r, static_cast<std::uint32_t>(t_ns / hal::kNsPerSecond));
    put<std::uint32_t>(r, static_cast<std::uint32_t>(t_ns % hal::kNsPerSecond));
    put<std::uint32_t>(r, static_cast<std::uint32_t>(packet.size()));  // incl_len
    put<std::uint32_t>(r, static_cast<std::uint32_t>(packet.size()));  // orig_len: kept whole
    r.append(reinterpret_cast<const char*>(packet.data()), packet.size());
    return r;
}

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
    // The fds close with files_, after the flush above.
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
    UniqueFd fd(::open(path.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644));
    if (!fd) throw RecordingError(path.string() + ": cannot open: " + std::strerror(errno));
    OpenFile& file = files_[key];
    file.fd = std::move(fd);
    if (stream == kPpsFile) {
        file.buffer.append(kPpsHeader);
        file.buffer += '\n';
    } else if (const auto linktype = pcap_linktype(stream)) {
        // Written at once: a file listed in the manifest is a valid capture from the start.
        file.buffer = pcap_file_header(*linktype);
        if (!flush_file(file)) {
            // Records after a missing header would make the whole file unreadable: start over next time.
            (void)::ftruncate(file.fd.get(), 0);
            files_.erase(key);  // closes the fd
            throw RecordingError(path.string() + ": cannot write the pcap header");
        }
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
    const std::optional<std::string> record = format_record(stream, t_rx, bytes);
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

std::optional<std::string> RecordingWriter::format_record(std::string_view stream, hal::MonoTime t_rx,
                                                          std::span<const char> bytes) const {
    const std::string_view text(bytes.data(), bytes.size());
    const std::span<const std::uint8_t> raw(reinterpret_cast<const std::uint8_t*>(bytes.data()),
                                            bytes.size());
    if (stream == kNmeaFile) return format_nmea_record(t_rx, text);
    if (stream == kPpsFile) {
        if (text.find('\n') != std::string_view::npos) return std::nullopt;
        return std::string(text) + "\n";
    }
    if (stream == kWifiPcapStream) return pcap_record(t_rx, raw);
    if (stream == kFtmPcapStream) {
        if (!is_one_netlink_message(bytes)) return std::nullopt;
        // The nlmon cooked header comes from the ftm.pcap module, so the two writers cannot drift.
        return pcap_record(t_rx, wifi::nl80211::ftm_pcap_packet(raw));
    }
    return std::nullopt;
}

bool RecordingWriter::flush_file(OpenFile& file) {
    bool ok = true;
    std::size_t done = 0;
    while (done < file.buffer.size()) {
        const ssize_t n = ::write(file.fd.get(), file.buffer.data() + done, file.buffer.size() - done);
        if (n < 0 && errno == EINTR) continue;
        if (n <= 0) {
            ++counters_.write_errors;
            spdlog::error("recording {}: write failed: {}; {} bytes lost", dir_.string(),
                          std::strerror(errno), file.buffer.size() - done);
            ok = false;
            break;
        }
        done += static_cast<std::size_t>(n);
        counters_.bytes += static_cast<std::uint64_t>(n);
    }
    // Dropped even after an error: a full disk must not grow the daemon's memory.
    file.buffer.clear();
    return ok;
}

void RecordingWriter::flush() {
    for (auto& [key, file] : files_) {
        if (!file.buffer.empty()) flush_file(file);
    }
}

}  // namespace seampos::drivers::replay
