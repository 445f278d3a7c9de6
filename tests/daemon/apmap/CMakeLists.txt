# The AP map: entry encoding and the SQLite store (unit), kill -9 survival (integration).
find_package(PkgConfig REQUIRED)
if(NOT TARGET PkgConfig::SQLITE3_TEST)
    pkg_check_modules(SQLITE3_TEST REQUIRED IMPORTED_TARGET sqlite3)
endif()
add_executable(test_apmap test_ap_map.cpp test_ap_map_store.cpp test_ap_map_sync.cpp)
target_link_libraries(test_apmap PRIVATE seampos_daemon_lib seampos_test_support seampos_warnings
    PkgConfig::SQLITE3_TEST)
gtest_discover_tests(test_apmap PROPERTIES LABELS unit)

add_executable(test_apmap_crash test_ap_map_crash.cpp)
target_link_libraries(test_apmap_crash PRIVATE seampos_daemon_lib seampos_test_support seampos_warnings)
gtest_discover_tests(test_apmap_crash PROPERTIES LABELS integration)
