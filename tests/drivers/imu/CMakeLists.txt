# IIO decoder tests: type strings, scan layouts, scan decoding, the iio/ folder files.
add_executable(test_iio test_iio_decode.cpp test_iio_layout.cpp)
target_link_libraries(test_iio PRIVATE seampos_drivers_decode seampos_test_support seampos_warnings)
gtest_discover_tests(test_iio PROPERTIES LABELS unit DISCOVERY_TIMEOUT 30)
