# `seampos eval`: replay a recording through one engine per device and score it.
add_library(seampos_eval STATIC
    eval.cpp
    eval_aps.cpp
    eval_command.cpp
    eval_metrics.cpp
    eval_peer_bus.cpp
    eval_replay.cpp
    eval_report.cpp
    eval_score.cpp
    eval_thesis.cpp
    eval_truth.cpp
)
target_link_libraries(seampos_eval
    PUBLIC seampos_sim seampos_engine seampos_drivers nlohmann_json::nlohmann_json CLI11::CLI11
    PRIVATE seampos_warnings)
