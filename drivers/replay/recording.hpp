// Recording folders (docs/recording-format.md): the manifest, the line-record
// files, and the writer that the daemon's --record option taps raw bytes into.
// Parsing functions are pure; only RecordingWriter and the read_* functions touch files.
#pragma once

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "drivers/common/unique_fd.hpp"
#include "hal/address.hpp"
#include "hal/measurement.hpp"
#include "hal/source.hpp"
#include "hal/time.hpp"

namespace seampos::drivers::replay {

inline constexpr std::string_view kManifestFile = "recording.json";
inline constexpr std::string_view kFormatName = "seampos-recording";
inline constexpr int kFormatVersion = 1;
inline constexpr std::string_view kNmeaFile = "gnss.nmea";
inline constexpr std::string_view kPpsFile = "pps.csv";
inline constexpr std::string_view kPpsHeader = "t_assert_ns,sequence";
inline constexpr std::string_view kTruthHeader = "t_ns,device,east_m,north_m,up_m";

// Anything wrong with a recording as a whole; the message names the file (and line).
struct RecordingError : std::runtime_error {
    using std::runtime_error::runtime_error;
};

struct GeoOrigin {
    double lat_deg = 0.0;
    double lon_deg = 0.0;
    double h_m = 0.0;  // height above the WGS84 ellipsoid
};

struct DeviceEntry {
    std::string id;
    std::optional<hal::BdAddr> bd_addr;
    std::optional<hal::MacAddress> wifi_mac;
    std::vector<std::string> streams;  // file names inside <id>/, e.g. "gnss.nmea"
    std::optional<std::chrono::year_month_day> nmea_initial_date;
    bool has_stream(std::string_view stream) const;
};

struct Manifest {
    int version = kFormatVersion;
    std::string created_by;
    std::optional<GeoOrigin> origin;
    std::vector<DeviceEntry> devices;
    std::optional<std::string> truth;  // file name relative to the folder
    std::optional<std::string> aps;
    const DeviceEntry* find_device(std::string_view id) const;
    DeviceEntry* find_device(std::string_view id);
};

// `where` names the source in error messages (usually the file path).
Manifest parse_manifest(std::string_view json_text, const std::string& where);
Manifest read_manifest(const std::filesystem::path& dir);
// Stable text: same manifest, same bytes (keys in a fixed order, 2-space indent).
std::string manifest_to_json(const Manifest& manifest);
// Writes DIR/recording.json through a temporary file and rename(2), so a reader
// (or a crash) never sees a half-written manifest.
void write_manifest(const std::filesystem::path& dir, const Manifest& manifest);

// Device ids name folders: letters, digits, '_', '-', '.', and not "." or "..".
bool is_valid_device_id(std::string_view id);

// Parses "YYYY-MM-DD"; empty on anything else (including impossible dates).
std::optional<std::chrono::year_month_day> parse_iso_date(std::string_view text);
std::string format_iso_date(std::chrono::year_month_day date);

// --- line records -------------------------------------------------------------

// One "<t_mono_ns> <bytes>" record of gnss.nmea, without its LF. `line` points into the input.
struct NmeaRecord {
    hal::MonoTime t_rx;
    std::string_view line;
};
std::optional<NmeaRecord> parse_nmea_record(std::string_view record);
// The record with its LF; empty when `bytes` holds an LF (it could not be read back).
std::optional<std::string> format_nmea_record(hal::MonoTime t_rx, std::string_view bytes);

// A dropped line: where and why. Readers log these as warnings and count them.
struct BadLine {
    std::string file;
    std::size_t line = 0;
    std::string reason;
    std::string to_string() const;
};

struct ReadReport {
    std::uint64_t records = 0;
    std::uint64_t bad = 0;
    std::vector<BadLine> bad_lines;  // the first kMaxKeptBadLines of them
    static constexpr std::size_t kMaxKeptBadLines = 100;
    void add_bad(const std::filesystem::path& file, std::size_t line, std::string reason);
};

// A whole gnss.nmea file read into memory; records point into `text`.
struct NmeaFile {
    std::string text;
    std::vector<NmeaRecord> records;
    ReadReport report;
};
NmeaFile read_nmea_file(const std::filesystem::path& file);

std::vector<hal::PpsEdge> read_pps_csv(const std::filesystem::path& file,
                                       const std::string& device, ReadReport& report);

struct TruthRow {
    hal::UtcTime t;
    std::string device;
    double east_m = 0.0;
    double north_m = 0.0;
    double up_m = 0.0;
};
// Columns are found by header name; extra columns are ignored, except that with
// `zones` given it receives the optional "zone" column ("outdoor", "1-wall", ...),
// one entry per returned row (empty strings when the file has no such column).
std::vector<TruthRow> read_truth_csv(const std::filesystem::path& file, ReadReport& report,
                                     std::vector<std::string>* zones = nullptr);

// --- writer -------------------------------------------------------------------

struct WriterCounters {
    std::uint64_t records = 0;
    std::uint64_t bytes = 0;
    // Unsupported stream, an LF inside a line record, or a packet a pcap cannot
    // hold (empty, over kPcapSnapLen, a time before 0 or past 2106, an ftm.pcap
    // record that is not exactly one netlink message).
    std::uint64_t dropped = 0;
    std::uint64_t write_errors = 0;
};

// The pcap streams (docs/recording-format.md): classic pcap 2.4 in host byte
// order with the nanosecond magic 0xa1b23c4d; record time = t_rx (device
// CLOCK_MONOTONIC) in seconds + nanoseconds.
inline constexpr std::string_view kWifiPcapStream = "wifi.pcap";  // LINKTYPE_IEEE802_11_RADIOTAP
inline constexpr std::string_view kFtmPcapStream = "ftm.pcap";    // LINKTYPE_NETLINK, nlmon cooked header
inline constexpr std::uint32_t kPcapMagicNs = 0xa1b23c4d;
inline constexpr std::uint32_t kPcapSnapLen = 262144;  // libpcap's MAXIMUM_SNAPLEN
inline constexpr std::size_t kPcapFileHeaderBytes = 24;
inline constexpr std::size_t kPcapRecordHeaderBytes = 16;
// The 24-byte file header for `linktype`; one record (16-byte header + packet),
// nothing when the packet or the time cannot be stored (see `dropped`).
std::string pcap_file_header(std::uint32_t linktype);
std::optional<std::string> pcap_record(hal::MonoTime t_rx, std::span<const std::uint8_t> packet);

// The recorder: seamposd --record DIR. Buffers records per file and appends them on
// flush() (and whenever a buffer passes kFlushBytes), so a killed daemon loses at
// most what was not flushed. Every write(2) holds whole records; only SIGKILL inside
// a multi-page write can cut a file's last record, which readers drop as a torn tail.
class RecordingWriter final : public hal::RawTap {
public:
    static constexpr std::size_t kFlushBytes = 64 * 1024;
    // Creates DIR (and parents) and writes recording.json. Throws RecordingError.
    explicit RecordingWriter(std::filesystem::path dir, std::string created_by = "seamposd");
    ~RecordingWriter() override;
    RecordingWriter(const RecordingWriter&) = delete;
    RecordingWriter& operator=(const RecordingWriter&) = delete;

    // Throws RecordingError for an id that cannot name a folder (is_valid_device_id).
    void add_device(const std::string& device_id);
    void set_origin(const GeoOrigin& origin);
    void set_nmea_initial_date(const std::string& device_id, std::chrono::year_month_day date);
    void set_truth_file(const std::string& file_name);
    // Streams: "gnss.nmea" (bytes = one framed line), "pps.csv" (bytes = decimal
    // "t_assert_ns,sequence" row, as the PPS driver formats it), "wifi.pcap"
    // (bytes = one radiotap frame as captured) and "ftm.pcap" (bytes = one
    // netlink message as received; the FTM source taps the nl80211 family
    // announcement first). Others are dropped. A pcap file gets its header the
    // moment it is created, so it is a valid (empty) capture even before a flush.
    void on_raw(std::string_view device, std::string_view stream, hal::MonoTime t_rx,
                std::span<const char> bytes) override;
    void flush();
    const Manifest& manifest() const { return manifest_; }
    const WriterCounters& counters() const { return counters_; }
    const std::filesystem::path& dir() const { return dir_; }

private:
    struct OpenFile {
        UniqueFd fd;
        std::string buffer;
    };
    OpenFile& file_for(const std::string& device, std::string_view stream);
    std::optional<std::string> format_record(std::string_view stream, hal::MonoTime t_rx,
                                             std::span<const char> bytes) const;
    bool flush_file(OpenFile& file);  // false when a write failed (the rest of the buffer is lost)
    void save_manifest();

    std::filesystem::path dir_;
    Manifest manifest_;
    std::map<std::string, OpenFile> files_;  // key "<device>/<stream>"
    WriterCounters counters_;
};

}  // namespace seampos::drivers::replay
