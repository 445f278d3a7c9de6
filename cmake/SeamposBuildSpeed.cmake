# Build-time reductions that do not change what is built (docs/ci.md has the
# measurements). Included by the top-level CMakeLists.txt, which calls
# seampos_speed_up_build() once every subdirectory has defined its targets, so
# no other CMakeLists.txt needs to know about it.
#
# Precompiled headers for the test executables only. Measured on this
# project with GCC 12 (docs/ci.md): loading a .gch costs about 1.4 CPU-s per TU
# even for the standard headers alone (a 100 MB image), and nlohmann-json in a
# .gch adds ~2.5 CPU-s of deferred template work to every TU that loads it. A
# library TU here parses less than that, so a PCH made the libraries slower.
# Every test TU, though, also parses gtest, and for those the PCH of the
# standard headers, Eigen/Core and gtest measured about 8 % less CPU. One donor
# target builds that .gch once per build tree, and every test
# executable reuses it (REUSE_FROM). GCC only accepts a .gch built with the
# same code-affecting flags; CMake adds -Winvalid-pch, so with -Werror a target
# whose flags differ fails loudly instead of silently taking the slow path, and
# targets that add their own -O/-f/-m/-g options get a PCH of their own.
#
# Clang (the fuzz preset) builds no tests, so it gets no PCH.

# The linker gcc/clang call (-fuse-ld=): lld (Debian package lld) links the
# ~45 executables faster than GNU ld (bfd). Empty: the compiler's default.
# Called at include time, before any subdirectory defines a target, so every
# executable and shared library gets it.
set(SEAMPOS_LINKER "" CACHE STRING "Linker passed as -fuse-ld= (lld, gold; empty: compiler default)")
if(SEAMPOS_LINKER)
    add_link_options(-fuse-ld=${SEAMPOS_LINKER})
endif()

# Off by default; the ci-* presets turn it on (docs/ci.md).
option(SEAMPOS_PCH "Precompile the common headers of the test executables (GCC)" OFF)

set(SEAMPOS_PCH_TEST_HEADERS
    <algorithm> <array> <chrono> <cmath> <cstdint> <cstdio> <cstring> <filesystem>
    <fstream> <functional> <map> <memory> <optional> <random> <set> <span> <sstream>
    <stdexcept> <string> <string_view> <vector>
    <Eigen/Core> <gtest/gtest.h>)

# Every buildsystem target defined in `dir` and below.
function(_seampos_collect_targets dir out_var)
    get_property(targets DIRECTORY "${dir}" PROPERTY BUILDSYSTEM_TARGETS)
    get_property(subdirs DIRECTORY "${dir}" PROPERTY SUBDIRECTORIES)
    foreach(sub IN LISTS subdirs)
        _seampos_collect_targets("${sub}" sub_targets)
        list(APPEND targets ${sub_targets})
    endforeach()
    set(${out_var} ${targets} PARENT_SCOPE)
endfunction()

# True when the target compiles C++ sources of its own.
function(_seampos_compiles_cxx target out_var)
    set(result FALSE)
    get_target_property(type ${target} TYPE)
    if(type MATCHES "^(STATIC_LIBRARY|SHARED_LIBRARY|MODULE_LIBRARY|OBJECT_LIBRARY|EXECUTABLE)$")
        get_target_property(sources ${target} SOURCES)
        foreach(src IN LISTS sources)
            if(src MATCHES "\\.(cpp|cc|cxx)$")
                set(result TRUE)
                break()
            endif()
        endforeach()
    endif()
    set(${out_var} ${result} PARENT_SCOPE)
endfunction()

# True when the target links gtest (directly or through seampos_test_support).
function(_seampos_is_test target out_var)
    get_target_property(libs ${target} LINK_LIBRARIES)
    set(result FALSE)
    if(libs AND (libs MATCHES "seampos_test_support" OR libs MATCHES "GTest::"))
        set(result TRUE)
    endif()
    set(${out_var} ${result} PARENT_SCOPE)
endfunction()

# True when the target sets flags that change what GCC accepts in a .gch.
function(_seampos_has_own_codegen_flags target out_var)
    get_target_property(opts ${target} COMPILE_OPTIONS)
    set(result FALSE)
    foreach(opt IN LISTS opts)
        if(opt MATCHES "-(O|f|m|g)")
            set(result TRUE)
        endif()
    endforeach()
    set(${out_var} ${result} PARENT_SCOPE)
endfunction()

# The donor: an object library whose only job is to build the .gch with the
# project's common flags and include paths.
function(_seampos_add_pch_donor name headers_var)
    add_library(${name} OBJECT "${PROJECT_SOURCE_DIR}/cmake/pch_dummy.cpp")
    target_link_libraries(${name} PRIVATE ${ARGN})
    target_precompile_headers(${name} PRIVATE ${${headers_var}})
endfunction()

# Eigen's include path, so a test that does not link Eigen itself still
# compiles if GCC ever rejects the .gch and parses the headers instead.
function(_seampos_apply_test_pch target)
    _seampos_has_own_codegen_flags(${target} own_flags)
    target_include_directories(${target} SYSTEM PRIVATE
        $<TARGET_PROPERTY:Eigen3::Eigen,INTERFACE_INCLUDE_DIRECTORIES>)
    if(own_flags)
        target_precompile_headers(${target} PRIVATE ${SEAMPOS_PCH_TEST_HEADERS})
    else()
        target_precompile_headers(${target} REUSE_FROM seampos_pch_test)
    endif()
endfunction()

# Unity (jumbo) builds: CMake concatenates up to SEAMPOS_UNITY_BATCH_SIZE
# sources of one target into one TU, so gtest, Eigen, nlohmann-json, spdlog and
# the standard headers are parsed (and their templates instantiated) once per
# batch instead of once per file. Off by default, so build trees configured
# before this option existed do not rebuild everything; the CI presets turn it
# on (CMakePresets.json, the ci-* presets). Files of one target that define
# the same name in an anonymous namespace (or as `static`) cannot share a TU:
# such a file goes into SEAMPOS_UNITY_SKIP_FILES_BUILTIN below and is compiled
# on its own (nobody renames anything in someone else's file for this); a whole
# target can be taken out with SEAMPOS_UNITY_EXCLUDE(_BUILTIN) (docs/ci.md).
option(SEAMPOS_UNITY "Unity (jumbo) build of the libraries and tests (CI presets)" OFF)
set(SEAMPOS_UNITY_BATCH_SIZE 8 CACHE STRING "Sources per unity TU (SEAMPOS_UNITY)")
set(SEAMPOS_UNITY_EXCLUDE "" CACHE STRING
    "Targets built without unity batches although SEAMPOS_UNITY is on (;-list)")
# Targets whose sources clash when concatenated (docs/ci.md lists the clash of each).
set(SEAMPOS_UNITY_EXCLUDE_BUILTIN
    # test_waploc.cpp and test_wifi_chain.cpp both define kUtc0Ns (and kC) in
    # an anonymous namespace, and tests/engine_wifi is edited every day.
    test_engine_wifi
    # test_nl80211_ftm_dataset.cpp and test_nl80211_pcap.cpp both define
    # kFamily: two of its three files would be compiled alone anyway.
    test_nl80211
    # test_wifi_integration.cpp's fixtures live in an anonymous namespace;
    # included into a unity TU, GCC sees them as header-defined types and
    # -Wsubobject-linkage (-Werror) rejects the TEST_F classes built on them.
    test_daemon_wifi
)
# Single files (relative to the source root) that clash with another file of
# their target: compiled on their own, the rest of the target stays batched.
set(SEAMPOS_UNITY_SKIP_FILES_BUILTIN
    drivers/gnss/gpsd_source.cpp   # its own kNmeaStream vs gnss/nmea_stream.hpp's
    tools/sim/gnss_sim.cpp         # kNsPerS in an anonymous namespace, as in world.cpp
    tests/daemon/core/test_time_protocol.cpp  # parse_line() in an anonymous namespace, as in test_protocol.cpp
    tests/drivers/replay/test_tty_source.cpp     # local kLines shadows test_roundtrip.cpp's (-Wshadow)
    tests/tools/cli/test_import_nmea.cpp    # kS in an anonymous namespace
    # The WiFi chain files under daily edit (issue #5): ftm_locator.cpp defines
    # unit_from, Problem and Line in an anonymous namespace, as waploc.cpp does;
    # the others are compiled alone too, so the next helper added there cannot
    # break the engine's batch.
    engine/wifi/ftm/ftm_locator.cpp
    engine/wifi/waploc.cpp
    engine/wifi/waploc_problem.cpp
    engine/wifi/chain.cpp
    engine/wifi/chain_locate.cpp
    engine/wifi/chain_ftm.cpp
)

function(_seampos_skip_unity_files target)
    get_target_property(sources ${target} SOURCES)
    get_target_property(src_dir ${target} SOURCE_DIR)
    foreach(src IN LISTS sources)
        if(src MATCHES "^\\$<")
            continue()
        endif()
        cmake_path(ABSOLUTE_PATH src BASE_DIRECTORY "${src_dir}" NORMALIZE OUTPUT_VARIABLE abs)
        cmake_path(RELATIVE_PATH abs BASE_DIRECTORY "${PROJECT_SOURCE_DIR}" OUTPUT_VARIABLE rel)
        if(rel IN_LIST SEAMPOS_UNITY_SKIP_FILES_BUILTIN)
            set_source_files_properties("${abs}" TARGET_DIRECTORY ${target}
                PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
        endif()
    endforeach()
endfunction()

function(_seampos_apply_unity targets)
    foreach(target IN LISTS targets)
        _seampos_compiles_cxx(${target} compiles)
        if(NOT compiles OR target IN_LIST SEAMPOS_UNITY_EXCLUDE
           OR target IN_LIST SEAMPOS_UNITY_EXCLUDE_BUILTIN)
            continue()
        endif()
        set_target_properties(${target} PROPERTIES
            UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE ${SEAMPOS_UNITY_BATCH_SIZE})
        _seampos_skip_unity_files(${target})
    endforeach()
endfunction()

function(seampos_speed_up_build)
    _seampos_collect_targets("${PROJECT_SOURCE_DIR}" all_targets)
    if(SEAMPOS_UNITY)
        _seampos_apply_unity("${all_targets}")
    endif()
    if(NOT SEAMPOS_PCH OR NOT SEAMPOS_BUILD_TESTS OR NOT CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
        return()
    endif()
    # tests/ found GTest in its own directory scope; the donor lives here.
    find_package(GTest REQUIRED)
    # Collected before the donor exists, so the donor is not one of them.
    _seampos_collect_targets("${PROJECT_SOURCE_DIR}" targets)
    _seampos_add_pch_donor(seampos_pch_test SEAMPOS_PCH_TEST_HEADERS
        seampos_warnings Eigen3::Eigen GTest::gtest)
    foreach(target IN LISTS targets)
        _seampos_compiles_cxx(${target} compiles)
        _seampos_is_test(${target} is_test)
        if(compiles AND is_test)
            _seampos_apply_test_pch(${target})
        endif()
    endforeach()
endfunction()
