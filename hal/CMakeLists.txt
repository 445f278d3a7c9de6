add_library(seampos_hal INTERFACE)
target_include_directories(seampos_hal INTERFACE ${PROJECT_SOURCE_DIR})
target_compile_features(seampos_hal INTERFACE cxx_std_20)
