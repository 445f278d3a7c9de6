# drivers/common: reconnect backoff, the reopening skeleton, UniqueFd, byte order.
add_executable(test_drivers_common test_reconnect.cpp test_reopening_source.cpp)
target_link_libraries(test_drivers_common PRIVATE seampos_drivers_common seampos_test_support seampos_warnings)
gtest_discover_tests(test_drivers_common DISCOVERY_TIMEOUT 30 PROPERTIES LABELS unit)
