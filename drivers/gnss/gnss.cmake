# GNSS: NMEA sentences, epochs and stream framing, and libgps's gps_data_t into
# measurements (pure; gps.h is needed for the struct, libgps is not linked).
# The sources: a tty, and a running gpsd through libgps.
target_sources(seampos_drivers_decode PRIVATE
    gnss/nmea.cpp
    gnss/nmea_epoch.cpp
    gnss/nmea_stream.cpp
    gnss/gpsd_decode.cpp)
target_include_directories(seampos_drivers_decode SYSTEM PUBLIC ${LIBGPS_INCLUDE_DIRS})

add_library(seampos_drivers_gnss STATIC
    gnss/tty_source.cpp
    gnss/gpsd_source.cpp)
target_link_libraries(seampos_drivers_gnss
    PUBLIC seampos_drivers_decode seampos_drivers_common PkgConfig::LIBGPS
    PRIVATE seampos_warnings spdlog::spdlog)
