find_package(benchmark REQUIRED CONFIG)
add_executable(bench_nmea bench_nmea.cpp)
target_link_libraries(bench_nmea PRIVATE seampos_drivers benchmark::benchmark seampos_warnings)
target_compile_definitions(bench_nmea PRIVATE SEAMPOS_SHARED_DIR="${SEAMPOS_SHARED_DIR}")
