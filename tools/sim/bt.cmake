target_sources(seampos_sim PRIVATE bt_sim.cpp)
