# NMEA driver: sentence decoding, epoch assembly, stream framing, and the
# comparison against gpsd's regression outputs.
add_executable(test_gnss
    test_nmea_sentences.cpp
    test_nmea_epoch.cpp
    test_nmea_stream.cpp
    test_gpsd_regress.cpp)
target_link_libraries(test_gnss PRIVATE seampos_drivers seampos_test_support
    nlohmann_json::nlohmann_json seampos_warnings)
gtest_discover_tests(test_gnss DISCOVERY_TIMEOUT 30)
