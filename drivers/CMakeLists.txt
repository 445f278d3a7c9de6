# One library for all drivers; each driver is one file pair listed in registry.cpp.
add_library(seampos_drivers STATIC
    registry.cpp
    gnss/nmea.cpp
    gnss/nmea_epoch.cpp
    gnss/nmea_stream.cpp
    gnss/tty_source.cpp
    replay/recording.cpp
    replay/replay_source.cpp
)
target_link_libraries(seampos_drivers
    PUBLIC seampos_hal nlohmann_json::nlohmann_json
    PRIVATE seampos_warnings)
