# The systemd unit and its service user. The unit folder comes from systemd's
# pkg-config file when present (e.g. /lib/systemd/system), relative to the prefix otherwise.
pkg_get_variable(SEAMPOS_SYSTEMD_UNITDIR systemd systemdsystemunitdir)
if(NOT SEAMPOS_SYSTEMD_UNITDIR OR NOT CMAKE_INSTALL_PREFIX STREQUAL "/usr")
    set(SEAMPOS_SYSTEMD_UNITDIR "${CMAKE_INSTALL_PREFIX}/lib/systemd/system")
endif()
set(SEAMPOS_SYSUSERS_DIR "${CMAKE_INSTALL_PREFIX}/lib/sysusers.d")

install(FILES seamposd.service DESTINATION ${SEAMPOS_SYSTEMD_UNITDIR})
install(FILES seampos.sysusers DESTINATION ${SEAMPOS_SYSUSERS_DIR} RENAME seampos.conf)
