# One library for all drivers; each driver is one file pair listed in registry.cpp.
add_library(seampos_drivers STATIC
    registry.cpp
    gnss/nmea.cpp
    gnss/nmea_epoch.cpp
    gnss/nmea_stream.cpp
    gnss/tty_source.cpp
    replay/recording.cpp
    replay/record_files.cpp
    replay/recording_writer.cpp
    replay/replay_source.cpp
)
target_link_libraries(seampos_drivers
    PUBLIC seampos_hal nlohmann_json::nlohmann_json
    PRIVATE seampos_warnings spdlog::spdlog)
# gpsd (libgps) and PPS (kernel RFC 2783 through pps-tools' header, GPIO through libgpiod 1.6).
pkg_check_modules(LIBGPS REQUIRED IMPORTED_TARGET libgps)
pkg_check_modules(LIBGPIOD REQUIRED IMPORTED_TARGET libgpiod)
target_sources(seampos_drivers PRIVATE
    gnss/gpsd_decode.cpp
    gnss/gpsd_source.cpp
    pps/pps_csv.cpp
    pps/kernel_pps.cpp
    pps/gpio_pps.cpp)
target_link_libraries(seampos_drivers PUBLIC PkgConfig::LIBGPS PRIVATE PkgConfig::LIBGPIOD)

# Inertial sensors (IIO): its own fragment.
include(imu/imu.cmake)
include(wifi/wifi.cmake)
include(wifi/nl80211.cmake)
