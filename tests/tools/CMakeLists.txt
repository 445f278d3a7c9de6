add_subdirectory(cli)
add_subdirectory(sim)
add_subdirectory(eval)
add_subdirectory(plot)
