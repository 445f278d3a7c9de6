# Reserved for the SILS module (engine/sils/README.md): an interface target today,
# so the Engine and the build already name it.
add_library(seampos_engine_sils INTERFACE)
target_link_libraries(seampos_engine_sils INTERFACE seampos_engine_core)
