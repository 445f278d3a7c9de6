# The drivers in two layers, so a decoder can be tested and fuzzed without any
# device library:
#  - seampos_drivers_decode: pure decoders and the recording formats (bytes or
#    files in, measurements out). No device, no socket; its only system library
#    is zlib (the 802.11 FCS). The nl80211 message decoder is its own library,
#    seampos_drivers_nl80211_decode, because it needs libnl-3's attribute parser.
#  - the I/O sources, one library per driver family, each linking only its own
#    system libraries: seampos_drivers_gnss (libgps), seampos_drivers_pps
#    (libgpiod), seampos_drivers_wifi (libnl-genl sockets), seampos_drivers_replay
#    (libpcap: recordings and replay).
# seampos_drivers is the registry (registry.cpp, the one table of drivers) and
# links every family: what the daemon and the tools link.
pkg_check_modules(LIBGPS REQUIRED IMPORTED_TARGET libgps)
pkg_check_modules(LIBGPIOD REQUIRED IMPORTED_TARGET libgpiod)
pkg_check_modules(LIBNL3 REQUIRED IMPORTED_TARGET libnl-3.0)
pkg_check_modules(LIBNL_GENL REQUIRED IMPORTED_TARGET libnl-genl-3.0)
pkg_check_modules(LIBPCAP REQUIRED IMPORTED_TARGET libpcap)
pkg_check_modules(ZLIB_WIFI REQUIRED IMPORTED_TARGET zlib)

add_library(seampos_drivers_decode STATIC)
target_link_libraries(seampos_drivers_decode
    PUBLIC seampos_hal nlohmann_json::nlohmann_json
    PRIVATE seampos_warnings spdlog::spdlog)

include(common/common.cmake)
include(gnss/gnss.cmake)
include(pps/pps.cmake)
include(imu/imu.cmake)
include(wifi/wifi.cmake)
include(replay/replay.cmake)

add_library(seampos_drivers STATIC registry.cpp)
target_link_libraries(seampos_drivers
    PUBLIC seampos_drivers_decode seampos_drivers_gnss seampos_drivers_pps seampos_drivers_wifi
           seampos_drivers_replay
    PRIVATE seampos_warnings)
