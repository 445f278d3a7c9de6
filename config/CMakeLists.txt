install(FILES seampos.toml DESTINATION ${CMAKE_INSTALL_SYSCONFDIR}/seampos)
