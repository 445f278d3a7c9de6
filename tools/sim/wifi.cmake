# WiFi beacon simulator (docs/sim-wifi.md): AP clocks, beacon frames, wifi.pcap, aps.csv.
pkg_check_modules(ZLIB_PC REQUIRED IMPORTED_TARGET zlib)
target_sources(seampos_sim PRIVATE
    wifi_sim.cpp
    wifi_spec_parse.cpp
    wifi_frame.cpp
    wifi_ftm.cpp
    ap_clock.cpp)
target_link_libraries(seampos_sim PRIVATE PkgConfig::ZLIB_PC)
