target_sources(seampos_sim PRIVATE wifi_sim.cpp)
