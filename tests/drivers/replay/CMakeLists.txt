# Recordings, replay, the tty source and the driver registry.
add_executable(test_replay
    test_manifest.cpp
    test_roundtrip.cpp
    test_pacing.cpp
    test_tty_source.cpp
    test_registry.cpp
    test_writer_pcap.cpp
)
target_link_libraries(test_replay PRIVATE seampos_tools seampos_drivers seampos_test_support
    seampos_warnings PkgConfig::GEOGRAPHICLIB)
target_compile_definitions(test_replay PRIVATE
    SEAMPOS_CLI_PATH="$<TARGET_FILE:seampos>"
    SEAMPOS_DEMO_DIR="${PROJECT_BINARY_DIR}/demo-recording")
add_dependencies(test_replay seampos demo_recording)
gtest_discover_tests(test_replay DISCOVERY_TIMEOUT 30)
