# The systemd unit and its service user. Installed to a prefix of /usr, they go
# where systemd's pkg-config file says (on Debian /lib/systemd/system and
# /usr/lib/sysusers.d; packagers stage them with DESTDIR). Under any other
# prefix the folders are relative, so `cmake --install --prefix DIR` puts them
# under DIR/lib/... and never outside the chosen prefix.
set(SEAMPOS_SYSTEMD_UNITDIR "lib/systemd/system")
set(SEAMPOS_SYSUSERS_DIR "lib/sysusers.d")
if(CMAKE_INSTALL_PREFIX STREQUAL "/usr")
    pkg_get_variable(_seampos_unitdir systemd systemdsystemunitdir)
    pkg_get_variable(_seampos_sysusersdir systemd sysusersdir)
    if(_seampos_unitdir)
        set(SEAMPOS_SYSTEMD_UNITDIR "${_seampos_unitdir}")
    endif()
    if(_seampos_sysusersdir)
        set(SEAMPOS_SYSUSERS_DIR "${_seampos_sysusersdir}")
    endif()
endif()
# tests/install checks the installed tree against these.
set(SEAMPOS_SYSTEMD_UNITDIR "${SEAMPOS_SYSTEMD_UNITDIR}" PARENT_SCOPE)
set(SEAMPOS_SYSUSERS_DIR "${SEAMPOS_SYSUSERS_DIR}" PARENT_SCOPE)

install(FILES seamposd.service DESTINATION ${SEAMPOS_SYSTEMD_UNITDIR})
install(FILES seampos.sysusers DESTINATION ${SEAMPOS_SYSUSERS_DIR} RENAME seampos.conf)
