// Whole-field number parsing for the text formats the drivers read (pps.csv,
// IIO sysfs files): the field must be nothing but the number.
#pragma once

#include <charconv>
#include <string_view>
#include <system_error>

namespace seampos::drivers {

template <class T>
bool parse_whole(std::string_view s, T& out) {
    if (s.empty()) return false;
    const auto r = std::from_chars(s.data(), s.data() + s.size(), out);
    return r.ec == std::errc{} && r.ptr == s.data() + s.size();
}

}  // namespace seampos::drivers
