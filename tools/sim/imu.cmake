target_sources(seampos_sim PRIVATE imu_sim.cpp)
