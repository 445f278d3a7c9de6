# WiFi (docs/wifi.md, docs/nl80211.md). Pure: radiotap, beacon and monitor-frame
# decoding (zlib for the FCS); nl80211 messages and the ftm.pcap record framing
# in their own library, which needs libnl-3's message and attribute code (not
# libnl-genl). The sources: the genl socket, the monitor capture, FTM sessions.
target_sources(seampos_drivers_decode PRIVATE
    wifi/radiotap.cpp
    wifi/beacon.cpp
    wifi/monitor_frame.cpp)
target_link_libraries(seampos_drivers_decode PRIVATE PkgConfig::ZLIB_WIFI)

add_library(seampos_drivers_nl80211_decode STATIC
    wifi/nl80211_msg.cpp
    wifi/nl80211_parse.cpp
    wifi/ftm_pcap_records.cpp)
target_link_libraries(seampos_drivers_nl80211_decode
    PUBLIC seampos_hal PkgConfig::LIBNL3
    PRIVATE seampos_warnings)

add_library(seampos_drivers_wifi STATIC
    wifi/nl80211_socket.cpp
    wifi/monitor_source.cpp
    wifi/ftm_source.cpp)
target_link_libraries(seampos_drivers_wifi
    PUBLIC seampos_drivers_decode seampos_drivers_nl80211_decode seampos_drivers_common
    PRIVATE seampos_warnings PkgConfig::LIBNL_GENL)
