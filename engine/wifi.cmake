# engine/sync, engine/allan, engine/waploc, engine/wifi_position (issue #5; docs/sync.md, docs/waploc.md)
target_sources(seampos_engine PRIVATE
    ${CMAKE_CURRENT_LIST_DIR}/allan.cpp
    ${CMAKE_CURRENT_LIST_DIR}/sync.cpp
    ${CMAKE_CURRENT_LIST_DIR}/locate_common.cpp
    ${CMAKE_CURRENT_LIST_DIR}/waploc.cpp
    ${CMAKE_CURRENT_LIST_DIR}/waploc_problem.cpp
    ${CMAKE_CURRENT_LIST_DIR}/wifi_position.cpp
    ${CMAKE_CURRENT_LIST_DIR}/shared_clock.cpp
    ${CMAKE_CURRENT_LIST_DIR}/wifi_chain.cpp
    ${CMAKE_CURRENT_LIST_DIR}/wifi_chain_locate.cpp
    ${CMAKE_CURRENT_LIST_DIR}/wifi_chain_ftm.cpp
    ${CMAKE_CURRENT_LIST_DIR}/ftm_locator.cpp
    ${CMAKE_CURRENT_LIST_DIR}/ap_tracker.cpp)
