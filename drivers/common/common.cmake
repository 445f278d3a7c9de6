# What every I/O source shares: the reopening skeleton with its backoff, the
# clock-pair sampling (reconnect.hpp, parse_number.hpp, le_bytes.hpp and
# unique_fd.hpp are header-only).
add_library(seampos_drivers_common STATIC
    common/clock_pair.cpp
    common/reopening_source.cpp)
target_link_libraries(seampos_drivers_common PUBLIC seampos_hal PRIVATE seampos_warnings)
