# `seampos plot`: draws an evaluation with matplotlib (tools/plot/seampos_plot.py).
add_library(seampos_plot STATIC
    plot_command.cpp
)
target_link_libraries(seampos_plot PUBLIC seampos_eval CLI11::CLI11 PRIVATE seampos_warnings)
