# engine/estimation: Allan deviation, the clock model, Cramér-Rao bounds, the
# shared least squares, Kalman update and covariance inverse.
add_executable(test_engine_estimation
    test_allan.cpp test_clock_model.cpp test_covariance.cpp test_crlb.cpp test_kalman.cpp test_least_squares.cpp)
target_link_libraries(test_engine_estimation PRIVATE seampos_engine seampos_test_support seampos_warnings)
gtest_discover_tests(test_engine_estimation PROPERTIES LABELS unit)
