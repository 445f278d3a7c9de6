find_package(GTest REQUIRED)
include(GoogleTest)

# Tests that read ../shared/data: they fail under CI=true when it is missing and skip elsewhere.
add_library(seampos_test_support INTERFACE)
target_include_directories(seampos_test_support INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(seampos_test_support INTERFACE
    SEAMPOS_SHARED_DIR="${SEAMPOS_SHARED_DIR}"
    SEAMPOS_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    SEAMPOS_BINARY_DIR="${PROJECT_BINARY_DIR}")
target_link_libraries(seampos_test_support INTERFACE GTest::gtest GTest::gtest_main)

# One folder per source folder: tests/engine/estimation tests engine/estimation.
add_subdirectory(hal)
add_subdirectory(engine)
add_subdirectory(drivers)
add_subdirectory(daemon)
add_subdirectory(tools)
add_subdirectory(systemd)
add_subdirectory(install)
