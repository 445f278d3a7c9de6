# AP clock sync, AP localisation, WiFi positioning, FTM (docs/wifi-chain.md).
seampos_engine_library(seampos_engine_wifi
    ap_tracker.cpp
    chain.cpp
    chain_locate.cpp
    locate_common.cpp
    position.cpp
    shared_clock.cpp
    sync.cpp
    waploc.cpp
    waploc_problem.cpp
    chain_ftm.cpp
    ftm/ftm_locator.cpp)
target_link_libraries(seampos_engine_wifi PUBLIC seampos_engine_core)
