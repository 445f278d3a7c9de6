#include "drivers/pps/pps_csv.hpp"
#include "drivers/common/parse_number.hpp"

#include <charconv>

namespace seampos::drivers::pps {

std::string format_pps_row(const hal::PpsEdge& edge) {
    return std::to_string(hal::to_ns(edge.t_assert)) + "," + std::to_string(edge.sequence);
}

std::optional<hal::PpsEdge> parse_pps_row(std::string_view row, const std::string& device) {
    if (!row.empty() && row.back() == '\r') row.remove_suffix(1);
    const auto comma = row.find(',');
    if (comma == std::string_view::npos) return std::nullopt;
    std::int64_t t_ns = 0;
    std::uint64_t sequence = 0;
    // A leading '+' or a second comma is not a row this project writes.
    if (!parse_whole(row.substr(0, comma), t_ns) || !parse_whole(row.substr(comma + 1), sequence)) {
        return std::nullopt;
    }
    return hal::PpsEdge{device, hal::mono_from_ns(t_ns), sequence};
}

}  // namespace seampos::drivers::pps
