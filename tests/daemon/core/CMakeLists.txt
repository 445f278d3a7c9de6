# seamposd: protocol, config and event-loop unit tests, and integration tests
# that run the real seamposd binary against real sockets, gpsd's own clients
# and a real gpsd.
add_executable(test_daemon_unit
    test_protocol.cpp
    test_config.cpp
    test_counters.cpp
    test_event_loop.cpp
    test_time_protocol.cpp
)
target_link_libraries(test_daemon_unit PRIVATE seampos_daemon_lib seampos_test_support seampos_warnings)
gtest_discover_tests(test_daemon_unit DISCOVERY_TIMEOUT 30 PROPERTIES LABELS unit)

add_executable(test_daemon_integration test_integration.cpp test_gpsd_clients.cpp
    test_clock_integration.cpp test_gpsd_daemon.cpp harness.cpp)
target_link_libraries(test_daemon_integration PRIVATE seampos_protocol nlohmann_json::nlohmann_json
    seampos_test_support seampos_warnings)
target_compile_definitions(test_daemon_integration PRIVATE
    SEAMPOSD_PATH="$<TARGET_FILE:seamposd>"
    DEMO_RECORDING_DIR="${PROJECT_BINARY_DIR}/demo-recording")
add_dependencies(test_daemon_integration seamposd demo_recording)
gtest_discover_tests(test_daemon_integration DISCOVERY_TIMEOUT 30
    PROPERTIES LABELS integration TIMEOUT 120)

# The WiFi chain through seamposd: a simulated Table 4-1 recording, ?APMAP on
# the real socket, the AP map across a restart and a kill -9 (docs/ap-map.md).
add_executable(test_daemon_wifi test_wifi_integration.cpp harness.cpp)
target_link_libraries(test_daemon_wifi PRIVATE seampos_daemon_lib nlohmann_json::nlohmann_json
    seampos_test_support seampos_warnings)
target_compile_definitions(test_daemon_wifi PRIVATE
    SEAMPOSD_PATH="$<TARGET_FILE:seamposd>"
    SEAMPOS_TOOL_PATH="$<TARGET_FILE:seampos>")
add_dependencies(test_daemon_wifi seamposd seampos)
gtest_discover_tests(test_daemon_wifi DISCOVERY_TIMEOUT 30
    PROPERTIES LABELS integration TIMEOUT 120)
