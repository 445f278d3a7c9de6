# NMEA driver: sentence decoding, epoch assembly, stream framing, and the
# comparison against gpsd's regression outputs.
add_executable(test_gnss
    test_nmea_sentences.cpp
    test_nmea_epoch.cpp
    test_nmea_stream.cpp
    test_gpsd_regress.cpp)
target_link_libraries(test_gnss PRIVATE seampos_drivers_decode seampos_test_support
    nlohmann_json::nlohmann_json seampos_warnings)
gtest_discover_tests(test_gnss DISCOVERY_TIMEOUT 30)

# The gpsd source's decoder (libgps's gps_data_t into measurements); the test
# fills gps_data_t with libgps's own clear functions, so it links the gnss family.
add_executable(test_gpsd_decode test_gpsd_decode.cpp)
target_link_libraries(test_gpsd_decode PRIVATE seampos_drivers_gnss seampos_test_support seampos_warnings)
gtest_discover_tests(test_gpsd_decode DISCOVERY_TIMEOUT 30 PROPERTIES LABELS unit)

# Real gpsd on a pty (needs /usr/sbin/gpsd and shared/data/gpsd-regress).
add_executable(test_sources_gpsd test_gpsd_live.cpp)
target_link_libraries(test_sources_gpsd PRIVATE seampos_drivers seampos_test_support seampos_warnings)
gtest_discover_tests(test_sources_gpsd DISCOVERY_TIMEOUT 30
    PROPERTIES LABELS integration TIMEOUT 60)

