# IIO inertial sensors: buffer layout and scan decoding (pure), the recorded iio/ folder.
target_sources(seampos_drivers PRIVATE
    imu/iio_decode.cpp
    imu/iio_layout.cpp
    imu/iio_files.cpp)
