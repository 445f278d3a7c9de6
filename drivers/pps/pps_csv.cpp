#include "drivers/pps/pps_csv.hpp"

#include <charconv>

namespace seampos::drivers::pps {

namespace {

template <class T>
bool parse_whole(std::string_view s, T& out) {
    if (s.empty()) return false;
    const auto r = std::from_chars(s.data(), s.data() + s.size(), out);
    return r.ec == std::errc{} && r.ptr == s.data() + s.size();
}

}  // namespace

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
