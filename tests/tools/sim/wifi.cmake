# wifi simulator tests (docs/sim-wifi.md)
pkg_check_modules(ZLIB_TEST_PC REQUIRED IMPORTED_TARGET zlib)
add_executable(test_wifi_units test_wifi_units.cpp)
target_link_libraries(test_wifi_units PRIVATE seampos_sim seampos_test_support seampos_warnings PkgConfig::ZLIB_TEST_PC)
gtest_discover_tests(test_wifi_units PROPERTIES LABELS unit)

find_program(TSHARK_EXECUTABLE tshark)
add_executable(test_wifi_pcap test_wifi_pcap.cpp)
target_link_libraries(test_wifi_pcap PRIVATE seampos_sim seampos_test_support seampos_warnings)
target_compile_definitions(test_wifi_pcap PRIVATE SEAMPOS_TSHARK="${TSHARK_EXECUTABLE}")
gtest_discover_tests(test_wifi_pcap PROPERTIES LABELS integration)

# FTM ranges: ftm.pcap through tshark and the replay, error statistics (docs/sim-wifi.md "FTM").
add_executable(test_wifi_ftm test_wifi_ftm.cpp)
target_link_libraries(test_wifi_ftm PRIVATE seampos_sim seampos_drivers seampos_test_support seampos_warnings)
target_compile_definitions(test_wifi_ftm PRIVATE SEAMPOS_TSHARK="${TSHARK_EXECUTABLE}")
gtest_discover_tests(test_wifi_ftm PROPERTIES LABELS integration)
