# The live FTM session source on a fake transport (drivers/wifi/ftm_source.hpp).
add_executable(test_ftm_source test_ftm_source.cpp)
target_link_libraries(test_ftm_source PRIVATE seampos_drivers seampos_test_support seampos_warnings)
gtest_discover_tests(test_ftm_source PROPERTIES LABELS unit DISCOVERY_TIMEOUT 30)
