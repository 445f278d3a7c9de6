add_library(seampos_engine STATIC
    arbiter.cpp
    crlb.cpp
    engine.cpp
    fix.cpp
    frame.cpp
    time.cpp
)
target_link_libraries(seampos_engine
    PUBLIC seampos_hal Eigen3::Eigen PkgConfig::GEOGRAPHICLIB
    PRIVATE seampos_warnings)
include(wifi.cmake)
