# `seampos sim`: scenarios to recordings. Each source simulator adds its files
# from its own fragment so the pieces stay separate.
pkg_check_modules(LIBPCAP REQUIRED IMPORTED_TARGET libpcap)
add_library(seampos_sim STATIC
    scenario.cpp
    world.cpp
    gnss_sim.cpp
    simulate.cpp
    sim_command.cpp
    core_toml.cpp
    core_scenario_items.cpp
    core_gnss.cpp
)
target_include_directories(seampos_sim PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_definitions(seampos_sim PRIVATE
    SEAMPOS_SOURCE_SCENARIOS="${PROJECT_SOURCE_DIR}/scenarios"
    SEAMPOS_INSTALLED_SCENARIOS="${CMAKE_INSTALL_FULL_DATADIR}/seampos/scenarios")
target_link_libraries(seampos_sim
    PUBLIC seampos_tools seampos_drivers Eigen3::Eigen tomlplusplus::tomlplusplus CLI11::CLI11
    PRIVATE seampos_warnings PkgConfig::GEOGRAPHICLIB PkgConfig::LIBPCAP)
include(wifi.cmake)
include(bt.cmake)
include(imu.cmake)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/scenarios/ DESTINATION ${CMAKE_INSTALL_DATADIR}/seampos/scenarios
    FILES_MATCHING PATTERN "*.toml")
