# The AP map: entry type, APMAP JSON encoding and its SQLite (WAL) store (docs/ap-map.md).
pkg_check_modules(SQLITE3 REQUIRED IMPORTED_TARGET sqlite3)
target_sources(seampos_daemon_lib PRIVATE ap_map.cpp ap_map_store.cpp)
target_link_libraries(seampos_daemon_lib PRIVATE PkgConfig::SQLITE3)
