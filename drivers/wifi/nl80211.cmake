# nl80211 messages (pure, on libnl-genl buffers), the genl socket, the ftm.pcap
# recording stream and the monitor capture source (docs/nl80211.md).
pkg_check_modules(LIBNL3 REQUIRED IMPORTED_TARGET libnl-3.0 libnl-genl-3.0)
if(NOT TARGET PkgConfig::LIBPCAP)
    pkg_check_modules(LIBPCAP REQUIRED IMPORTED_TARGET libpcap)
endif()
target_sources(seampos_drivers PRIVATE
    wifi/nl80211_msg.cpp
    wifi/nl80211_parse.cpp
    wifi/nl80211_socket.cpp
    wifi/nl80211_pcap.cpp
    wifi/monitor_source.cpp
    wifi/ftm_source.cpp)
target_link_libraries(seampos_drivers PUBLIC PkgConfig::LIBNL3 PRIVATE PkgConfig::LIBPCAP)
