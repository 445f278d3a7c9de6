target_sources(seampos_sim PRIVATE imu_sim.cpp imu_walk.cpp imu_iio.cpp)
