# nl80211 message round trips, the FTM dataset through the range path, ftm.pcap,
# the beacon BPF filter (unit); the monitor source on a radiotap TAP (integration).
find_package(PkgConfig REQUIRED)
if(NOT TARGET PkgConfig::LIBPCAP)
    pkg_check_modules(LIBPCAP REQUIRED IMPORTED_TARGET libpcap)
endif()
add_executable(test_nl80211 test_nl80211_msg.cpp test_nl80211_ftm_dataset.cpp test_nl80211_pcap.cpp)
target_link_libraries(test_nl80211 PRIVATE seampos_drivers_wifi seampos_drivers_replay seampos_test_support seampos_warnings PkgConfig::LIBPCAP)
gtest_discover_tests(test_nl80211 PROPERTIES LABELS unit DISCOVERY_TIMEOUT 30)

add_executable(test_monitor test_monitor_tap.cpp)
target_link_libraries(test_monitor PRIVATE seampos_drivers seampos_test_support seampos_warnings)
gtest_discover_tests(test_monitor PROPERTIES LABELS integration DISCOVERY_TIMEOUT 30)
