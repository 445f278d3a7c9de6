# The device-clock → UTC mapper (docs/time.md).
seampos_engine_library(seampos_engine_time clock_mapper.cpp)
target_link_libraries(seampos_engine_time PUBLIC seampos_engine_core)
