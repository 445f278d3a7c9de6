# WiFi driver tests. nl80211 and capture tests have their own fragment.
find_package(PkgConfig REQUIRED)
if(NOT TARGET PkgConfig::ZLIB_WIFI_TEST)
    pkg_check_modules(ZLIB_WIFI_TEST REQUIRED IMPORTED_TARGET zlib)
endif()
find_program(TSHARK_EXECUTABLE tshark)

# Decoders on hand-built frames and the radiotap-library vectors (docs/wifi.md).
add_executable(test_wifi_decode test_radiotap.cpp test_beacon.cpp)
target_link_libraries(test_wifi_decode PRIVATE seampos_drivers_decode seampos_test_support seampos_warnings
    PkgConfig::ZLIB_WIFI_TEST)
gtest_discover_tests(test_wifi_decode PROPERTIES LABELS unit)

# Real captures against tshark, and wifi.pcap through the recording replay.
add_executable(test_wifi_captures test_captures.cpp test_wifi_replay.cpp)
target_link_libraries(test_wifi_captures PRIVATE seampos_drivers seampos_sim seampos_test_support
    seampos_warnings)
target_compile_definitions(test_wifi_captures PRIVATE SEAMPOS_TSHARK="${TSHARK_EXECUTABLE}")
gtest_discover_tests(test_wifi_captures PROPERTIES LABELS integration)

# The simulator's encoder against the driver's decoder.
add_executable(test_wifi_sim_roundtrip test_sim_roundtrip.cpp)
target_link_libraries(test_wifi_sim_roundtrip PRIVATE seampos_drivers seampos_sim seampos_test_support
    seampos_warnings)
gtest_discover_tests(test_wifi_sim_roundtrip PROPERTIES LABELS unit)

include(nl80211.cmake)
include(ftm.cmake)
