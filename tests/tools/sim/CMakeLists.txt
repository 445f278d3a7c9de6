# Simulator tests: one fragment per source simulator.
include(core.cmake)
include(wifi.cmake)
include(bt.cmake)
include(imu.cmake)
