# imu simulator tests (docs/sim-imu.md, docs/iio.md)
add_executable(test_imu_sim test_imu_walk.cpp test_imu_iio.cpp)
target_link_libraries(test_imu_sim PRIVATE seampos_sim seampos_test_support seampos_warnings)
gtest_discover_tests(test_imu_sim PROPERTIES LABELS unit DISCOVERY_TIMEOUT 30)
