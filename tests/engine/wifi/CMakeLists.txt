# engine/sync, allan, waploc, wifi_position (issue #5). Label unit; each binary well under 20 s.
add_executable(test_engine_wifi
    test_sync.cpp
    test_waploc.cpp
    test_wifi_position.cpp
    test_wifi_chain.cpp
    test_waploc_wander.cpp
    test_waploc_three_positions.cpp
    test_waploc_synced.cpp
    test_shared_clock.cpp)
target_link_libraries(test_engine_wifi PRIVATE seampos_engine seampos_test_support seampos_warnings)
gtest_discover_tests(test_engine_wifi PROPERTIES LABELS unit)
# engine/ftm_locator and WifiChain's FTM part (docs/wifi-ftm-engine.md).
add_executable(test_engine_ftm test_ftm.cpp)
target_link_libraries(test_engine_ftm PRIVATE seampos_engine seampos_test_support seampos_warnings)
gtest_discover_tests(test_engine_ftm PROPERTIES LABELS unit)
