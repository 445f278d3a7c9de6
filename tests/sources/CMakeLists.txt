# gpsd, kernel PPS and GPIO PPS sources, and the systemd unit.
add_executable(test_sources test_gpsd_decode.cpp test_pps.cpp test_reconnect.cpp)
target_link_libraries(test_sources PRIVATE seampos_drivers seampos_test_support seampos_warnings)
gtest_discover_tests(test_sources DISCOVERY_TIMEOUT 30 PROPERTIES LABELS unit)

# Real gpsd on a pty (needs /usr/sbin/gpsd and shared/data/gpsd-regress).
add_executable(test_sources_gpsd test_gpsd_live.cpp)
target_link_libraries(test_sources_gpsd PRIVATE seampos_drivers seampos_test_support seampos_warnings)
gtest_discover_tests(test_sources_gpsd DISCOVERY_TIMEOUT 30
    PROPERTIES LABELS integration TIMEOUT 60)

# systemd-analyze verify and the offline security exposure of systemd/seamposd.service.
set(SEAMPOS_UNIT_MAX_EXPOSURE 2.2 CACHE STRING "Highest accepted systemd-analyze security exposure")
add_test(NAME systemd_unit
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_unit.sh
        ${PROJECT_SOURCE_DIR}/systemd ${CMAKE_CURRENT_BINARY_DIR}/unit-check ${SEAMPOS_UNIT_MAX_EXPOSURE})
set_tests_properties(systemd_unit PROPERTIES LABELS unit TIMEOUT 60)
