# core simulator tests: scenario files, world geometry, GNSS model, orchestration (docs/simulator.md)
add_executable(test_sim_core
    test_core_scenario.cpp
    test_core_world.cpp
    test_core_gnss.cpp
    test_core_simulate.cpp)
target_link_libraries(test_sim_core PRIVATE seampos_sim seampos_test_support seampos_warnings
    tomlplusplus::tomlplusplus PkgConfig::GEOGRAPHICLIB)
gtest_discover_tests(test_sim_core PROPERTIES LABELS unit)
