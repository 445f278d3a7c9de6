# The engine: one library per module over two shared ones (docs/engine.md).
#   estimation  no domain knowledge: solvers, filters, covariances, bounds
#   core        Fix, frame, clock mapping, peer messages, the arbiter
#   time, wifi, sils, unils  the modules; each links only core and estimation
#   seampos_engine  the Engine that feeds measurements to the modules
#
# The solvers are Eigen-heavy: unoptimised (Debug, the ASan preset) they run about
# 100x slower, which turns second-long solver tests into minutes. -O1 keeps them
# fast while the sanitizers still see every access.
function(seampos_engine_library name)
    add_library(${name} STATIC ${ARGN})
    target_link_libraries(${name} PRIVATE seampos_warnings)
    if(CMAKE_BUILD_TYPE STREQUAL "Debug")
        target_compile_options(${name} PRIVATE -O1)
    endif()
endfunction()

add_subdirectory(estimation)
add_subdirectory(core)
add_subdirectory(time)
add_subdirectory(wifi)
add_subdirectory(sils)
add_subdirectory(unils)

seampos_engine_library(seampos_engine engine.cpp)
target_link_libraries(seampos_engine PUBLIC
    seampos_engine_core seampos_engine_time seampos_engine_wifi seampos_engine_sils seampos_engine_unils)
