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
    std::optional<std::string> bd_addr;
    std::optional<std::string> wifi_mac;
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
// Columns are found by header name; extra columns (e.g. "zone") are ignored.
std::vector<TruthRow> read_truth_csv(const std::filesystem::path& file, ReadReport& report);

// --- writer -------------------------------------------------------------------

struct WriterCounters {
    std::uint64_t records = 0;
    std::uint64_t bytes = 0;
    std::uint64_t dropped = 0;  // unsupported stream or an LF inside a record
    std::uint64_t write_errors = 0;
};

// The recorder: seamposd --record DIR. Buffers records per file and appends them on
// flush() (and whenever a buffer passes kFlushBytes), so a killed daemon loses at
// most what was not flushed; every file always ends on a whole record.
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
    // Streams: "gnss.nmea" (bytes = one framed line) and "pps.csv" (bytes = decimal
    // "t_assert_ns,sequence" row, as the PPS driver formats it). Others are dropped.
    void on_raw(std::string_view device, std::string_view stream, hal::MonoTime t_rx,
                std::span<const char> bytes) override;
    void flush();
    const Manifest& manifest() const { return manifest_; }
    const WriterCounters& counters() const { return counters_; }
    const std::filesystem::path& dir() const { return dir_; }

private:
    struct OpenFile {
        int fd = -1;
        std::string buffer;
    };
    OpenFile& file_for(const std::string& device, std::string_view stream);
    void flush_file(OpenFile& file);
    void save_manifest();

    std::filesystem::path dir_;
    Manifest manifest_;
    std::map<std::string, OpenFile> files_;  // key "<device>/<stream>"
    WriterCounters counters_;
};

}  // namespace seampos::drivers::replay
