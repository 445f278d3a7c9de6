# `seampos plot` end to end (needs /usr/bin/python3 with matplotlib; skips without it unless CI=true).
add_executable(test_plot test_plot.cpp)
target_link_libraries(test_plot PRIVATE seampos_test_support nlohmann_json::nlohmann_json seampos_warnings)
target_compile_definitions(test_plot PRIVATE SEAMPOS_CLI="$<TARGET_FILE:seampos>")
add_dependencies(test_plot seampos demo_recording)
gtest_discover_tests(test_plot PROPERTIES LABELS integration)
