# The AP map: entry type, APMAP JSON encoding, its SQLite (WAL) store and the engine bridge (docs/ap-map.md).
pkg_check_modules(SQLITE3 REQUIRED IMPORTED_TARGET sqlite3)
target_sources(seampos_daemon_lib PRIVATE apmap/ap_map.cpp apmap/ap_map_store.cpp apmap/ap_map_sync.cpp)
target_link_libraries(seampos_daemon_lib PRIVATE PkgConfig::SQLITE3)
