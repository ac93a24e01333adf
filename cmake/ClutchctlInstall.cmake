# `cmake --install` of the C++ tree (not the wheel, which installs only the extension module):
#   component runtime: bin/clutchd, bin/clutch-plant, lib/libclutchctl.so.*, the DBC at
#     share/clutchctl/clutchctl.dbc, the deploy files under share/clutchctl/deploy/, and
#     share/doc/clutchctl/ (DEPLOY.md, CAN.md, LICENSE): what an ECU needs (`make ecu`);
#   component devel: headers under include/clutchctl/, the static core, the CMake package
#     (lib/cmake/clutchctl: clutchctl::core, clutchctl::capi) and the C API's pkg-config file
#     (lib/pkgconfig/clutchctl.pc).
# Rules without a component (the daemons in cpp/runtime) fall in "runtime".
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

set(CLUTCHCTL_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/clutchctl)
set(CLUTCHCTL_INSTALL_DBC ${CMAKE_INSTALL_DATADIR}/clutchctl/clutchctl.dbc)

# Two export sets: the C API's (a shared library holding the core inside: no Eigen for its
# users) and the core's (its headers need Eigen), so that a C program's find_package needs no
# Eigen (clutchctlConfig.cmake).
install(TARGETS clutchctl_core EXPORT clutchctlCoreTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT devel)
install(TARGETS clutchctl_capi EXPORT clutchctlCapiTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT runtime NAMELINK_COMPONENT devel)
# The core's headers keep their tree (controller/, model/, plant/, sim/) under include/clutchctl,
# so that installed and in-tree code include them alike: "controller/controller.hpp".
install(DIRECTORY cpp/controller cpp/model cpp/plant cpp/sim cpp/capi
  DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/clutchctl COMPONENT devel
  FILES_MATCHING PATTERN "*.hpp" PATTERN "*.h")
foreach(set clutchctlCoreTargets clutchctlCapiTargets)
  install(EXPORT ${set} NAMESPACE clutchctl:: DESTINATION ${CLUTCHCTL_INSTALL_CMAKEDIR} COMPONENT devel)
endforeach()
configure_package_config_file(cmake/clutchctlConfig.cmake.in
  ${PROJECT_BINARY_DIR}/clutchctlConfig.cmake
  INSTALL_DESTINATION ${CLUTCHCTL_INSTALL_CMAKEDIR}
  PATH_VARS CLUTCHCTL_INSTALL_DBC)
# 0.x: a minor version may change the interface.
write_basic_package_version_file(${PROJECT_BINARY_DIR}/clutchctlConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/clutchctlConfig.cmake ${PROJECT_BINARY_DIR}/clutchctlConfigVersion.cmake
  DESTINATION ${CLUTCHCTL_INSTALL_CMAKEDIR} COMPONENT devel)

# pkg-config for C programs (`cc prog.c $(pkg-config --cflags --libs clutchctl)`): the C API
# only, the prefix found from the file's own place (`cmake --install --prefix` anywhere).
file(RELATIVE_PATH CLUTCHCTL_PC_TO_PREFIX "${CMAKE_INSTALL_FULL_LIBDIR}/pkgconfig" "${CMAKE_INSTALL_PREFIX}")
string(REGEX REPLACE "/$" "" CLUTCHCTL_PC_TO_PREFIX "${CLUTCHCTL_PC_TO_PREFIX}")
configure_file(cmake/clutchctl.pc.in ${PROJECT_BINARY_DIR}/clutchctl.pc @ONLY)
install(FILES ${PROJECT_BINARY_DIR}/clutchctl.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig COMPONENT devel)

install(FILES can/clutchctl.dbc DESTINATION ${CMAKE_INSTALL_DATADIR}/clutchctl COMPONENT runtime)
install(FILES deploy/clutch.toml deploy/clutchd.service deploy/99-clutchd.rules
  DESTINATION ${CMAKE_INSTALL_DATADIR}/clutchctl/deploy COMPONENT runtime)
# clutchd.service's Documentation= names DEPLOY.md here.
install(FILES docs/DEPLOY.md docs/CAN.md LICENSE DESTINATION ${CMAKE_INSTALL_DOCDIR} COMPONENT runtime)
