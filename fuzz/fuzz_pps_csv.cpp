// pps.csv rows: every input line either fails to parse or parses into an edge
// that formats back to a row parsing to the same edge.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "drivers/pps/pps_csv.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    std::string_view text(reinterpret_cast<const char*>(data), size);
    while (!text.empty()) {
        const auto nl = text.find('\n');
        const std::string_view line = text.substr(0, nl);
        text = nl == std::string_view::npos ? std::string_view() : text.substr(nl + 1);
        const auto edge = seampos::drivers::pps::parse_pps_row(line, "pps0");
        if (!edge) continue;
        const auto again = seampos::drivers::pps::parse_pps_row(
            seampos::drivers::pps::format_pps_row(*edge), "pps0");
        if (!again || again->t_assert != edge->t_assert || again->sequence != edge->sequence) std::abort();
    }
    return 0;
}
