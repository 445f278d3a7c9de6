# `seampos plot`: draws an evaluation with matplotlib (tools/plot/seampos_plot.py).
add_library(seampos_plot STATIC
    plot_command.cpp
)
target_link_libraries(seampos_plot PUBLIC seampos_eval CLI11::CLI11 PRIVATE seampos_warnings)

# Where the command looks for the script (plot_command.cpp find_script): the source
# copy when it runs from this build tree, the installed copy relative to the
# installed executable, then the configured prefix.
set(SEAMPOS_PLOT_SHARE_DIR ${CMAKE_INSTALL_DATADIR}/seampos)
file(RELATIVE_PATH _seampos_plot_from_bin
    ${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_BINDIR}
    ${CMAKE_INSTALL_PREFIX}/${SEAMPOS_PLOT_SHARE_DIR}/seampos_plot.py)
target_compile_definitions(seampos_plot PRIVATE
    SEAMPOS_PLOT_BUILD_DIR="${PROJECT_BINARY_DIR}"
    SEAMPOS_PLOT_SOURCE_SCRIPT="${CMAKE_CURRENT_SOURCE_DIR}/seampos_plot.py"
    SEAMPOS_PLOT_SCRIPT_FROM_BINDIR="${_seampos_plot_from_bin}"
    SEAMPOS_PLOT_INSTALLED_SCRIPT="${CMAKE_INSTALL_FULL_DATADIR}/seampos/seampos_plot.py")

install(PROGRAMS seampos_plot.py DESTINATION ${SEAMPOS_PLOT_SHARE_DIR})
