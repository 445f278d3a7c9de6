add_subdirectory(estimation)
add_subdirectory(core)
add_subdirectory(time)
add_subdirectory(wifi)
