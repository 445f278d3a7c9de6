// One row of a recording's pps.csv: "t_assert_ns,sequence" (header of the same
// name). The PPS sources hand these bytes (without the LF) to the recorder tap,
// and the replay reader parses the same rows, so both sides share this format.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include "hal/measurement.hpp"

namespace seampos::drivers::pps {

inline constexpr std::string_view kPpsCsvStream = "pps.csv";
inline constexpr std::string_view kPpsCsvHeader = "t_assert_ns,sequence";

// "123456789,42": the edge's device-monotonic time and its sequence, no LF.
std::string format_pps_row(const hal::PpsEdge& edge);

// Parses exactly "<int64>,<uint64>" (an optional trailing CR is accepted, as a
// file written on another system may have one). Anything else, including the
// header line, gives nullopt.
std::optional<hal::PpsEdge> parse_pps_row(std::string_view row, const std::string& device);

}  // namespace seampos::drivers::pps
