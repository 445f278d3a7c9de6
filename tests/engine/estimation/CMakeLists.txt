# engine/estimation: Allan deviation, the clock model, Cramér-Rao bounds.
add_executable(test_engine_estimation test_allan.cpp test_clock_model.cpp test_crlb.cpp)
target_link_libraries(test_engine_estimation PRIVATE seampos_engine seampos_test_support seampos_warnings)
gtest_discover_tests(test_engine_estimation PROPERTIES LABELS unit)
