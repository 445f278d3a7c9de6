# The seampos tool: import-nmea, the demo recording, the client commands.
add_executable(test_cli test_import_nmea.cpp test_demo.cpp test_client.cpp)
target_link_libraries(test_cli PRIVATE seampos_tools seampos_drivers seampos_test_support
    seampos_warnings PkgConfig::GEOGRAPHICLIB)
target_compile_definitions(test_cli PRIVATE
    SEAMPOS_CLI_PATH="$<TARGET_FILE:seampos>"
    SEAMPOS_DEMO_DIR="${PROJECT_BINARY_DIR}/demo-recording")
add_dependencies(test_cli seampos demo_recording)
gtest_discover_tests(test_cli DISCOVERY_TIMEOUT 30)
