// A module's counters as it lists them itself: STATUS shows every counter of a
// list by its name, so a counter added to a module reaches clients (and
// docs/socket-api.md's check) without the daemon naming it.
#pragma once

#include <cstdint>
#include <string_view>
#include <vector>

namespace seampos::hal {

struct CounterInfo {
    std::string_view name;     // snake_case, unique in its list: the STATUS field name
    std::uint64_t value = 0;
    std::string_view meaning;  // one line: what one count is
};

using CounterList = std::vector<CounterInfo>;

}  // namespace seampos::hal
