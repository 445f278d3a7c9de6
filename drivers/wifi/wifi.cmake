# WiFi: radiotap/beacon decoding and wifi.pcap reading (docs/wifi.md).
if(NOT TARGET PkgConfig::LIBPCAP)
    pkg_check_modules(LIBPCAP REQUIRED IMPORTED_TARGET libpcap)
endif()
if(NOT TARGET PkgConfig::ZLIB_WIFI)
    pkg_check_modules(ZLIB_WIFI REQUIRED IMPORTED_TARGET zlib)
endif()
target_sources(seampos_drivers PRIVATE
    wifi/radiotap.cpp
    wifi/beacon.cpp
    wifi/monitor_frame.cpp
    wifi/pcap_file.cpp
    common/pcap_writer.cpp)
target_link_libraries(seampos_drivers PRIVATE PkgConfig::LIBPCAP PkgConfig::ZLIB_WIFI)
