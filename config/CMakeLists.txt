# seamposd reads /etc/seampos/seampos.toml by default, so a /usr install puts it
# in /etc (GNUInstallDirs' full sysconfdir); other prefixes use PREFIX/etc.
if(CMAKE_INSTALL_PREFIX STREQUAL "/usr")
    set(SEAMPOS_CONFIG_DIR "${CMAKE_INSTALL_FULL_SYSCONFDIR}/seampos")
else()
    set(SEAMPOS_CONFIG_DIR "${CMAKE_INSTALL_SYSCONFDIR}/seampos")
endif()
set(SEAMPOS_CONFIG_DIR "${SEAMPOS_CONFIG_DIR}" PARENT_SCOPE)
install(FILES seampos.toml DESTINATION ${SEAMPOS_CONFIG_DIR})
# Deployment files (docs/configuration.md "Deployment files"): examples to copy
# or pass to --config, not read by default.
install(DIRECTORY deploy/ DESTINATION ${CMAKE_INSTALL_DATADIR}/seampos/config/deploy FILES_MATCHING PATTERN "*.toml")
