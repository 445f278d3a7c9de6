# `seampos eval`: replay a recording through one engine per device and score it.
add_library(seampos_eval STATIC
    eval_command.cpp
)
target_link_libraries(seampos_eval
    PUBLIC seampos_sim seampos_engine seampos_drivers nlohmann_json::nlohmann_json CLI11::CLI11
    PRIVATE seampos_warnings)
