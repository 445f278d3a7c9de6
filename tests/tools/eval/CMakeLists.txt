# The evaluator.
add_executable(test_eval test_metrics.cpp test_eval_demo.cpp test_eval_sim.cpp test_eval_aps.cpp)
target_link_libraries(test_eval PRIVATE seampos_eval seampos_test_support seampos_warnings)
add_dependencies(test_eval demo_recording)
gtest_discover_tests(test_eval PROPERTIES LABELS unit DISCOVERY_TIMEOUT 30)

# A short simulated Table 4-1 recording through seampos eval (AP scoring, the four test runs).
add_executable(test_eval_wifi test_eval_wifi.cpp)
target_link_libraries(test_eval_wifi PRIVATE seampos_eval seampos_test_support seampos_warnings)
# One ctest entry, one process: the three tests share the suite's simulation and
# evaluation (SetUpTestSuite), which discovered as three entries ran three times
# (about 55 s each under ASan; docs/ci.md).
add_test(NAME EvalWifi COMMAND test_eval_wifi)
set_tests_properties(EvalWifi PROPERTIES LABELS integration)

# Eval's engines are configured from a config file only: rewriting a
# recording's generating model changes no estimate (four evaluations, one process).
add_executable(test_eval_config test_eval_config.cpp)
target_link_libraries(test_eval_config PRIVATE seampos_eval seampos_test_support seampos_warnings)
add_test(NAME EvalConfiguredAsDeployed COMMAND test_eval_config)
set_tests_properties(EvalConfiguredAsDeployed PROPERTIES LABELS integration)
