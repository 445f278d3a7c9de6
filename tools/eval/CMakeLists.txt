# `seampos eval`: replay a recording through one engine per device and score it.

# The shipped config/seampos.toml, compiled in: eval's engines start from the
# file a deployment starts from (tools/eval/eval_config.hpp).
set(_seampos_shipped_config ${PROJECT_SOURCE_DIR}/config/seampos.toml)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${_seampos_shipped_config})
file(READ ${_seampos_shipped_config} SEAMPOS_SHIPPED_CONFIG_TOML)
configure_file(shipped_config.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/tools/eval/shipped_config.hpp @ONLY)

add_library(seampos_eval STATIC
    eval.cpp
    eval_aps.cpp
    eval_command.cpp
    eval_config.cpp
    eval_metrics.cpp
    eval_peer_bus.cpp
    eval_replay.cpp
    eval_report.cpp
    eval_score.cpp
    eval_thesis.cpp
    eval_truth.cpp
)
target_include_directories(seampos_eval PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(seampos_eval
    PUBLIC seampos_sim seampos_engine seampos_drivers nlohmann_json::nlohmann_json CLI11::CLI11
    PRIVATE seampos_daemon_config seampos_warnings)
