add_subdirectory(common)
add_subdirectory(gnss)
add_subdirectory(pps)
add_subdirectory(wifi)
add_subdirectory(imu)
add_subdirectory(replay)

# Every driver's counters carry a meaning (the registry's and the replay driver).
add_executable(test_driver_counters test_driver_counters.cpp)
target_link_libraries(test_driver_counters PRIVATE seampos_drivers seampos_test_support seampos_warnings)
add_dependencies(test_driver_counters demo_recording)
gtest_discover_tests(test_driver_counters DISCOVERY_TIMEOUT 30 PROPERTIES LABELS unit)
