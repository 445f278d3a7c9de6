# libFuzzer targets (fuzz preset, clang). Each also runs briefly as a ctest in that preset,
# seeded from its corpus folder.
set(SEAMPOS_FUZZ_SECONDS 20 CACHE STRING "Seconds each fuzz target runs under ctest")

# Every target joins `fuzz_all`, which the fuzz build preset builds (nothing else
# of the project is needed to fuzz).
add_custom_target(fuzz_all)
function(seampos_fuzz_target name)
    add_executable(${name} ${name}.cpp)
    add_dependencies(fuzz_all ${name})
    target_link_libraries(${name} PRIVATE ${ARGN} seampos_warnings)
    target_link_options(${name} PRIVATE -fsanitize=fuzzer)
    set(corpus ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name})
    set(work ${CMAKE_CURRENT_BINARY_DIR}/corpus-${name})
    add_test(NAME ${name}
        COMMAND ${CMAKE_COMMAND} -E env ASAN_OPTIONS=detect_leaks=1
            $<TARGET_FILE:${name}> -max_total_time=${SEAMPOS_FUZZ_SECONDS} -max_len=4096
            -timeout=10 -rss_limit_mb=2048 ${work} ${corpus})
    set_tests_properties(${name} PROPERTIES LABELS fuzz
        FIXTURES_REQUIRED ${name}_corpus)
    add_test(NAME ${name}_corpus_dir COMMAND ${CMAKE_COMMAND} -E make_directory ${work})
    set_tests_properties(${name}_corpus_dir PROPERTIES FIXTURES_SETUP ${name}_corpus)
endfunction()

seampos_fuzz_target(fuzz_nmea seampos_drivers_decode)
seampos_fuzz_target(fuzz_request seampos_protocol)
seampos_fuzz_target(fuzz_pps_csv seampos_drivers_decode)
seampos_fuzz_target(fuzz_iio seampos_drivers_decode)
include(wifi.cmake)
include(nl80211.cmake)
