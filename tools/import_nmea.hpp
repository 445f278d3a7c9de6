// `seampos import-nmea`: a plain NMEA log (gpsd's regression-log style) into a
// recording folder. The log has no receive times, so they are derived from the
// sentences' own times of day (the rule is in docs/cli.md and below).
#pragma once

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace seampos::tools {

struct ImportOptions {
    std::string device = "dev0";
    std::int64_t t0_ns = 1'000'000'000;  // receive time given to the first record
    std::int64_t step_ns = 1'000'000;    // spacing of records that carry no newer time
};

struct ImportedLog {
    struct Record {
        std::int64_t t_mono_ns;
        std::string bytes;
    };
    std::optional<std::chrono::year_month_day> initial_date;  // from "# Date: YYYY-MM-DD"
    std::vector<Record> records;
    std::uint64_t comment_lines = 0;
    std::uint64_t blank_lines = 0;
};

// Time of day (ns since midnight) of a sentence that carries one: GGA, RMC, GLL, ZDA,
// GST, GNS, GBS, GRS with a valid checksum. Empty otherwise.
std::optional<std::int64_t> sentence_time_of_day_ns(std::string_view line);

// Rule: the first record gets t0_ns; every later record gets the previous time plus
// step_ns, except that a sentence with a time of day moves the clock forward to
// (time of the first timed record) + (its time of day - the first time of day),
// counting a day each time the time of day falls back by more than 12 h.
// Records never go backwards, so the log's order is kept.
ImportedLog import_nmea_log(std::string_view text, const ImportOptions& options);

void write_imported(const ImportedLog& log, const ImportOptions& options,
                    const std::filesystem::path& out);

}  // namespace seampos::tools
