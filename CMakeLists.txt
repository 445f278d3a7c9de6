cmake_minimum_required(VERSION 3.25)
project(seampos VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

# Off for packagers and other compilers; every preset and CI turn it on.
option(SEAMPOS_WERROR "Treat warnings as errors" OFF)
option(SEAMPOS_BUILD_TESTS "Build the test suite" ON)
option(SEAMPOS_BUILD_BENCH "Build the benchmarks" ON)
option(SEAMPOS_BUILD_FUZZ "Build libFuzzer targets (clang only)" OFF)
# The one place the shared test data is located (gpsd regression logs, captures, IMU sets).
set(SEAMPOS_SHARED_DIR "${CMAKE_SOURCE_DIR}/../shared" CACHE PATH
    "Folder holding the shared test data (data/gpsd-regress, data/captures, ...)")

include(GNUInstallDirs)
include(cmake/SeamposBuildSpeed.cmake)
find_package(PkgConfig REQUIRED)
find_package(Eigen3 3.4 REQUIRED CONFIG)
find_package(nlohmann_json 3.10 REQUIRED CONFIG)
find_package(tomlplusplus 3 REQUIRED CONFIG)
find_package(CLI11 2 REQUIRED CONFIG)
find_package(spdlog 1.10 REQUIRED CONFIG)
pkg_check_modules(GEOGRAPHICLIB REQUIRED IMPORTED_TARGET geographiclib)
pkg_check_modules(SYSTEMD REQUIRED IMPORTED_TARGET libsystemd)

add_library(seampos_warnings INTERFACE)
target_compile_options(seampos_warnings INTERFACE
    -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor -Woverloaded-virtual
    -Wcast-align -Wnull-dereference -Wdouble-promotion -Wformat=2 -Wimplicit-fallthrough
    $<$<BOOL:${SEAMPOS_WERROR}>:-Werror>)

add_subdirectory(hal)
add_subdirectory(drivers)
add_subdirectory(engine)
add_subdirectory(daemon)
add_subdirectory(tools)
add_subdirectory(config)
add_subdirectory(systemd)

if(SEAMPOS_BUILD_TESTS OR SEAMPOS_BUILD_FUZZ)
    enable_testing()
endif()
if(SEAMPOS_BUILD_TESTS)
    add_subdirectory(tests)
endif()
if(SEAMPOS_BUILD_BENCH)
    add_subdirectory(bench)
endif()
if(SEAMPOS_BUILD_FUZZ)
    add_subdirectory(fuzz)
endif()

# Precompiled headers for the test executables defined above (cmake/SeamposBuildSpeed.cmake).
seampos_speed_up_build()

install(FILES README.md DESTINATION ${CMAKE_INSTALL_DOCDIR})
install(DIRECTORY docs/ DESTINATION ${CMAKE_INSTALL_DOCDIR})
