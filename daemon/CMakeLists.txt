# seampos_protocol: the pure gpsd-JSON protocol (tools and the fuzzer link it).
# seampos_daemon_lib: everything of seamposd but main(), so tests can drive it.
find_package(Git QUIET)
set(SEAMPOS_REV "${PROJECT_VERSION}")
if(GIT_FOUND)
    execute_process(COMMAND ${GIT_EXECUTABLE} -C ${PROJECT_SOURCE_DIR} describe --always --dirty
        OUTPUT_VARIABLE _seampos_git_rev OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET
        RESULT_VARIABLE _seampos_git_rc)
    if(_seampos_git_rc EQUAL 0 AND _seampos_git_rev)
        set(SEAMPOS_REV "${_seampos_git_rev}")
    endif()
endif()

add_library(seampos_protocol STATIC socket/protocol.cpp socket/encode.cpp)
target_link_libraries(seampos_protocol
    PUBLIC seampos_engine nlohmann_json::nlohmann_json
    PRIVATE seampos_warnings)
target_compile_definitions(seampos_protocol PRIVATE SEAMPOS_REV="${SEAMPOS_REV}")

# seampos_daemon_config: the configuration file's parser alone, so `seampos eval`
# configures its engines exactly as seamposd does from the same file.
add_library(seampos_daemon_config STATIC
    config/config.cpp
    config/daemon_tables.cpp
    config/engine_core.cpp
    config/engine_gnss.cpp
    config/engine_time.cpp
    config/engine_wifi.cpp
    config/sources.cpp
    config/table_reader.cpp
)
target_link_libraries(seampos_daemon_config
    PUBLIC seampos_drivers seampos_engine tomlplusplus::tomlplusplus
    PRIVATE seampos_warnings)

add_library(seampos_daemon_lib STATIC
    core/cli.cpp
    core/daemon.cpp
    core/event_loop.cpp
    core/notify.cpp
    socket/client_server.cpp
    socket/listener.cpp
)
target_link_libraries(seampos_daemon_lib
    PUBLIC seampos_daemon_config seampos_protocol seampos_drivers seampos_engine spdlog::spdlog
           tomlplusplus::tomlplusplus CLI11::CLI11 PkgConfig::SYSTEMD
    PRIVATE seampos_warnings)
target_compile_definitions(seampos_daemon_lib PRIVATE SEAMPOS_REV="${SEAMPOS_REV}")

add_executable(seamposd core/main.cpp)
target_link_libraries(seamposd PRIVATE seampos_daemon_lib seampos_warnings)
install(TARGETS seamposd RUNTIME DESTINATION ${CMAKE_INSTALL_SBINDIR})
include(apmap/apmap.cmake)
