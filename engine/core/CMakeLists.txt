# What every module shares: Fix, local frame, clock mapping, peer messages, the
# arbiter, the engine's output contract.
seampos_engine_library(seampos_engine_core arbiter.cpp clock_mapping.cpp fix.cpp frame.cpp gnss_fix.cpp output.cpp)
target_link_libraries(seampos_engine_core PUBLIC seampos_engine_estimation seampos_hal PkgConfig::GEOGRAPHICLIB)
