# Kernel PPS and GPIO PPS sources, the pps.csv recording.
add_executable(test_pps test_pps.cpp)
target_link_libraries(test_pps PRIVATE seampos_drivers seampos_test_support seampos_warnings)
gtest_discover_tests(test_pps DISCOVERY_TIMEOUT 30 PROPERTIES LABELS unit)
