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

# Off by default until a full CI run has measured it (docs/ci.md).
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

function(seampos_speed_up_build)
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
