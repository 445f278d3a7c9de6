# Bluetooth simulator tests: byte encoders and btsnoop (unit), error models and the
# piconet schedule on a fake world (unit), the whole simulator with btmon/tshark (integration).
add_executable(test_bt_hci test_bt_hci.cpp)
target_link_libraries(test_bt_hci PRIVATE seampos_sim seampos_test_support seampos_warnings)
gtest_discover_tests(test_bt_hci PROPERTIES LABELS unit DISCOVERY_TIMEOUT 30)

add_executable(test_bt_model test_bt_model.cpp)
target_link_libraries(test_bt_model PRIVATE seampos_sim seampos_test_support seampos_warnings)
gtest_discover_tests(test_bt_model PROPERTIES LABELS unit DISCOVERY_TIMEOUT 30)

add_executable(test_bt_sim test_bt_sim.cpp bt_tools.cpp)
target_link_libraries(test_bt_sim PRIVATE seampos_sim seampos_test_support seampos_warnings)
gtest_discover_tests(test_bt_sim PROPERTIES LABELS integration DISCOVERY_TIMEOUT 30)
