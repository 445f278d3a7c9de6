# IIO inertial sensors: buffer layout and scan decoding, the recorded iio/ folder
# (all pure; no live source yet).
target_sources(seampos_drivers_decode PRIVATE
    imu/iio_decode.cpp
    imu/iio_layout.cpp
    imu/iio_files.cpp)
