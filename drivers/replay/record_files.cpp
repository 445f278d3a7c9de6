// Line-record files of a recording: gnss.nmea, pps.csv, truth.csv. A bad line is
// dropped, counted and logged with file:line; it never stops the rest of the file.
#include <algorithm>
#include <charconv>
#include <cstring>
#include <fstream>
#include <sstream>

#include <spdlog/spdlog.h>

#include "drivers/replay/recording.hpp"

namespace seampos::drivers::replay {

namespace fs = std::filesystem;

std::optional<NmeaRecord> parse_nmea_record(std::string_view record) {
    const auto space = record.find(' ');
    if (space == std::string_view::npos || space == 0) return std::nullopt;
    std::int64_t ns = 0;
    const char* end = record.data() + space;
    auto r = std::from_chars(record.data(), end, ns);
    if (r.ec != std::errc{} || r.ptr != end || record.front() == '+') return std::nullopt;
    return NmeaRecord{hal::mono_from_ns(ns), record.substr(space + 1)};
}

std::optional<std::string> format_nmea_record(hal::MonoTime t_rx, std::string_view bytes) {
    if (bytes.find('\n') != std::string_view::npos) return std::nullopt;
    std::string out = std::to_string(hal::to_ns(t_rx));
    out.reserve(out.size() + bytes.size() + 2);
    out += ' ';
    out.append(bytes);
    out += '\n';
    return out;
}

std::string BadLine::to_string() const {
    return file + ":" + std::to_string(line) + ": " + reason;
}

void ReadReport::add_bad(const fs::path& file, std::size_t line, std::string reason) {
    ++bad;
    if (bad_lines.size() < kMaxKeptBadLines) {
        BadLine b{file.string(), line, std::move(reason)};
        spdlog::warn("recording: dropped {}", b.to_string());
        bad_lines.push_back(std::move(b));
    } else if (bad_lines.size() == kMaxKeptBadLines && bad == kMaxKeptBadLines + 1) {
        spdlog::warn("recording: {}: more bad lines; only counting them now", file.string());
    }
}

namespace {

std::string slurp(const fs::path& file) {
    std::ifstream in(file, std::ios::binary);
    if (!in) throw RecordingError(file.string() + ": cannot open (" + std::strerror(errno) + ")");
    std::ostringstream text;
    text << in.rdbuf();
    return text.str();
}

// Calls fn(line_number, line) for each LF-terminated line; reports an unterminated tail.
template <class Fn>
void for_each_line(std::string_view text, const fs::path& file, ReadReport& report, Fn&& fn) {
    std::size_t pos = 0;
    std::size_t number = 0;
    while (pos < text.size()) {
        ++number;
        const auto lf = text.find('\n', pos);
        if (lf == std::string_view::npos) {
            report.add_bad(file, number, "no LF at end of file (truncated record)");
            return;
        }
        fn(number, text.substr(pos, lf - pos));
        pos = lf + 1;
    }
}

std::vector<std::string_view> split_csv(std::string_view line) {
    std::vector<std::string_view> out;
    std::size_t pos = 0;
    while (true) {
        const auto comma = line.find(',', pos);
        out.push_back(line.substr(pos, comma - pos));
        if (comma == std::string_view::npos) break;
        pos = comma + 1;
    }
    if (!out.empty() && !out.back().empty() && out.back().back() == '\r') {
        out.back().remove_suffix(1);  // tolerate CRLF files written by spreadsheets
    }
    return out;
}

template <class T>
bool parse_number(std::string_view text, T& out) {
    if (text.empty()) return false;
    auto r = std::from_chars(text.data(), text.data() + text.size(), out);
    return r.ec == std::errc{} && r.ptr == text.data() + text.size();
}

// Column index of each wanted name in a CSV header; throws if one is missing.
std::vector<std::size_t> find_columns(std::string_view header, const fs::path& file,
                                      std::initializer_list<std::string_view> wanted) {
    const auto names = split_csv(header);
    std::vector<std::size_t> idx;
    for (auto w : wanted) {
        std::size_t i = 0;
        while (i < names.size() && names[i] != w) ++i;
        if (i == names.size()) {
            throw RecordingError(file.string() + ":1: header lacks column \"" + std::string(w) +
                                 "\" (header is \"" + std::string(header) + "\")");
        }
        idx.push_back(i);
    }
    return idx;
}

}  // namespace

NmeaFile read_nmea_file(const fs::path& file) {
    NmeaFile out;
    out.text = slurp(file);
    for_each_line(out.text, file, out.report, [&](std::size_t number, std::string_view line) {
        if (auto rec = parse_nmea_record(line)) {
            out.records.push_back(*rec);
            ++out.report.records;
        } else {
            out.report.add_bad(file, number, "not \"<t_mono_ns> <bytes>\"");
        }
    });
    return out;
}

std::vector<hal::PpsEdge> read_pps_csv(const fs::path& file, const std::string& device,
                                       ReadReport& report) {
    const std::string text = slurp(file);
    std::vector<hal::PpsEdge> edges;
    std::vector<std::size_t> col;
    for_each_line(text, file, report, [&](std::size_t number, std::string_view line) {
        if (number == 1) {
            col = find_columns(line, file, {"t_assert_ns", "sequence"});
            return;
        }
        const auto f = split_csv(line);
        hal::PpsEdge e{device, {}, 0};
        std::int64_t t_ns = 0;
        if (f.size() <= std::max(col[0], col[1]) || !parse_number(f[col[0]], t_ns) ||
            !parse_number(f[col[1]], e.sequence)) {
            report.add_bad(file, number, "not \"t_assert_ns,sequence\" integers");
            return;
        }
        e.t_assert = hal::mono_from_ns(t_ns);
        edges.push_back(std::move(e));
        ++report.records;
    });
    if (col.empty()) throw RecordingError(file.string() + ": empty (no header line)");
    return edges;
}

std::vector<TruthRow> read_truth_csv(const fs::path& file, ReadReport& report,
                                     std::vector<std::string>* zones) {
    const std::string text = slurp(file);
    std::vector<TruthRow> rows;
    std::vector<std::size_t> col;
    std::optional<std::size_t> zone_col;
    for_each_line(text, file, report, [&](std::size_t number, std::string_view line) {
        if (number == 1) {
            col = find_columns(line, file, {"t_ns", "device", "east_m", "north_m", "up_m"});
            const auto names = split_csv(line);
            const auto z = std::find(names.begin(), names.end(), std::string_view("zone"));
            if (z != names.end()) zone_col = static_cast<std::size_t>(z - names.begin());
            return;
        }
        const auto f = split_csv(line);
        std::size_t need = 0;
        for (auto c : col) need = std::max(need, c + 1);
        TruthRow row;
        std::int64_t t_ns = 0;
        if (f.size() < need || !parse_number(f[col[0]], t_ns) || f[col[1]].empty() ||
            !parse_number(f[col[2]], row.east_m) || !parse_number(f[col[3]], row.north_m) ||
            !parse_number(f[col[4]], row.up_m)) {
            report.add_bad(file, number, "bad truth row");
            return;
        }
        row.t = hal::utc_from_ns(t_ns);
        row.device = std::string(f[col[1]]);
        // A row shorter than the zone column keeps an empty zone rather than being dropped.
        if (zones != nullptr) {
            zones->emplace_back(zone_col && *zone_col < f.size() ? f[*zone_col] : std::string_view{});
        }
        rows.push_back(std::move(row));
        ++report.records;
    });
    if (col.empty()) throw RecordingError(file.string() + ": empty (no header line)");
    return rows;
}

}  // namespace seampos::drivers::replay
