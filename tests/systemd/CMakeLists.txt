# systemd-analyze verify and the offline security exposure of systemd/seamposd.service.
set(SEAMPOS_UNIT_MAX_EXPOSURE 2.2 CACHE STRING "Highest accepted systemd-analyze security exposure")
add_test(NAME systemd_unit
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_unit.sh
        ${PROJECT_SOURCE_DIR}/systemd ${CMAKE_CURRENT_BINARY_DIR}/unit-check ${SEAMPOS_UNIT_MAX_EXPOSURE})
set_tests_properties(systemd_unit PROPERTIES LABELS unit TIMEOUT 60)
