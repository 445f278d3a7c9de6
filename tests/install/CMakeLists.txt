# `cmake --install` of this build tree into a staging folder (DESTDIR plus a
# prefix, so nothing can land on the build machine itself), then a check that
# every installed part is where a user or systemd looks for it.
add_test(NAME install_tree
    COMMAND ${CMAKE_COMMAND}
        -DBUILD_DIR=${PROJECT_BINARY_DIR}
        -DSTAGE=${CMAKE_CURRENT_BINARY_DIR}/stage
        -DPREFIX=/opt/seampos
        -DSBINDIR=${CMAKE_INSTALL_SBINDIR}
        -DBINDIR=${CMAKE_INSTALL_BINDIR}
        -DDOCDIR=${CMAKE_INSTALL_DOCDIR}
        -DDATADIR=${CMAKE_INSTALL_DATADIR}
        -DUNITDIR=${SEAMPOS_SYSTEMD_UNITDIR}
        -DSYSUSERSDIR=${SEAMPOS_SYSUSERS_DIR}
        -DCONFIGDIR=${SEAMPOS_CONFIG_DIR}
        -P ${CMAKE_CURRENT_SOURCE_DIR}/check_install.cmake)
set_tests_properties(install_tree PROPERTIES LABELS integration TIMEOUT 120)
