# PPS: the pps.csv recording (pure); kernel PPS (RFC 2783 through pps-tools'
# header, no library) and GPIO PPS (libgpiod 1.6).
target_sources(seampos_drivers_decode PRIVATE pps/pps_csv.cpp)

add_library(seampos_drivers_pps STATIC
    pps/kernel_pps.cpp
    pps/gpio_pps.cpp)
target_link_libraries(seampos_drivers_pps
    PUBLIC seampos_drivers_decode seampos_drivers_common
    PRIVATE seampos_warnings PkgConfig::LIBGPIOD)
