# The `seampos` command-line tool, its reusable pieces, and the demo recording.
add_library(seampos_tools STATIC
    client.cpp
    nmea_writer.cpp
    import_nmea.cpp
    demo.cpp
)
target_link_libraries(seampos_tools
    PUBLIC seampos_drivers nlohmann_json::nlohmann_json
    PRIVATE seampos_warnings PkgConfig::GEOGRAPHICLIB)

add_subdirectory(sim)
add_subdirectory(eval)
add_subdirectory(plot)

add_executable(seampos main.cpp)
target_link_libraries(seampos PRIVATE seampos_tools seampos_sim seampos_eval seampos_plot
    CLI11::CLI11 seampos_warnings)
install(TARGETS seampos RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

add_executable(seampos_make_demo make_demo.cpp)
target_link_libraries(seampos_make_demo PRIVATE seampos_tools CLI11::CLI11 seampos_warnings)

set(SEAMPOS_DEMO_DIR ${PROJECT_BINARY_DIR}/demo-recording)
add_custom_command(
    OUTPUT ${SEAMPOS_DEMO_DIR}/recording.json
    COMMAND seampos_make_demo ${SEAMPOS_DEMO_DIR}
    DEPENDS seampos_make_demo
    COMMENT "Writing the demo recording to ${SEAMPOS_DEMO_DIR}"
    VERBATIM)
add_custom_target(demo_recording ALL DEPENDS ${SEAMPOS_DEMO_DIR}/recording.json)
install(DIRECTORY ${SEAMPOS_DEMO_DIR}/ DESTINATION ${CMAKE_INSTALL_DATADIR}/seampos/demo-recording)
