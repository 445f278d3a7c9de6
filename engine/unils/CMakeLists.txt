# Reserved for the UNILS module (engine/unils/README.md): an interface target today,
# so the Engine and the build already name it.
add_library(seampos_engine_unils INTERFACE)
target_link_libraries(seampos_engine_unils INTERFACE seampos_engine_core)
