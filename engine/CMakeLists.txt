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
# The solvers are Eigen-heavy: unoptimised (Debug, the ASan preset) they run about
# 100x slower, which turns second-long solver tests into minutes. -O1 keeps them
# fast while the sanitizers still see every access.
if(CMAKE_BUILD_TYPE STREQUAL "Debug")
    target_compile_options(seampos_engine PRIVATE -O1)
endif()
