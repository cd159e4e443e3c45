# Install rules and the Debian package: `cpack -G DEB` in a build folder writes
# pitseg_<version>_<arch>.deb. Included last from the top-level CMakeLists, so every target exists.
include(GNUInstallDirs)

set(_units_dir /lib/systemd/system)      # Debian 12's place for packaged units
set(_etc_dir /etc/pitseg)
set(_doc_dir ${CMAKE_INSTALL_DATAROOTDIR}/doc/pitseg)

foreach(_exe pitseg pitsegd)
  if(TARGET ${_exe})
    install(TARGETS ${_exe} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  endif()
endforeach()

# Default configuration, documented field by field. conffiles: dpkg keeps a site's edits.
set(_conffiles "")
foreach(_cfg rig.yaml pitsegd.yaml)
  if(EXISTS ${PROJECT_SOURCE_DIR}/config/${_cfg})
    install(FILES ${PROJECT_SOURCE_DIR}/config/${_cfg} DESTINATION ${_etc_dir})
    string(APPEND _conffiles "${_etc_dir}/${_cfg}\n")
  endif()
endforeach()

file(GLOB _units ${PROJECT_SOURCE_DIR}/systemd/*.service ${PROJECT_SOURCE_DIR}/systemd/*.socket
     ${PROJECT_SOURCE_DIR}/systemd/*.timer)
if(_units)
  install(FILES ${_units} DESTINATION ${_units_dir})
endif()

install(FILES ${PROJECT_SOURCE_DIR}/README.md DESTINATION ${_doc_dir})
file(GLOB _docs ${PROJECT_SOURCE_DIR}/docs/*.md)
install(FILES ${_docs} DESTINATION ${_doc_dir}/docs)

set(CPACK_PACKAGE_NAME pitseg)
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "lidar ground segmentation for open-pit mining vehicles")
set(CPACK_PACKAGE_DESCRIPTION
    "pitseg labels every point of an RS-LiDAR-M1 scan ground or non-ground against a prior map of\n the site, with a map-free fallback: the pitseg command-line tool and the pitsegd daemon.")
set(PITSEG_PACKAGE_MAINTAINER "pitseg maintainers <pitseg@localhost>"
    CACHE STRING "Maintainer field of the Debian package")
set(CPACK_PACKAGE_CONTACT ${PITSEG_PACKAGE_MAINTAINER})
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_STRIP_FILES ON)  # debug info stays in the build; the package ships stripped binaries
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)  # pitseg_<version>_<arch>.deb
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_PRIORITY optional)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)  # Depends from dpkg-shlibdeps on the binaries
# procps: /bin/kill, the unit's ExecReload (SIGHUP reopens logs); adduser: the postinst creates
# the service account (User=pitseg).
set(CPACK_DEBIAN_PACKAGE_DEPENDS "procps, adduser")
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION ON)

# Maintainer scripts: conffiles always; systemd reloads only when the package ships a unit.
set(_control ${PROJECT_BINARY_DIR}/debian)
file(MAKE_DIRECTORY ${_control})
file(WRITE ${_control}/conffiles "${_conffiles}")
set(CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA ${_control}/conffiles)
if(_units)
  set(PITSEG_UNIT_NAMES "")
  foreach(_unit IN LISTS _units)
    get_filename_component(_name ${_unit} NAME)
    string(APPEND PITSEG_UNIT_NAMES " ${_name}")
  endforeach()
  string(STRIP "${PITSEG_UNIT_NAMES}" PITSEG_UNIT_NAMES)
  foreach(_script postinst prerm postrm)
    configure_file(${PROJECT_SOURCE_DIR}/cmake/debian/${_script}.in ${_control}/${_script} @ONLY
                   FILE_PERMISSIONS OWNER_READ OWNER_WRITE OWNER_EXECUTE GROUP_READ GROUP_EXECUTE
                                    WORLD_READ WORLD_EXECUTE)
    list(APPEND CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA ${_control}/${_script})
  endforeach()
endif()

set(CPACK_GENERATOR DEB)
include(CPack)
