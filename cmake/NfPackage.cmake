# Install rules and the Debian package (docs/install.md): `cmake --install` lays out the tree a
# Debian system expects, and CPack's DEB generator packs it (scripts/package.sh).
include(GNUInstallDirs)

install(TARGETS nfbench RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
if(TARGET nfbench-gui)
  install(TARGETS nfbench-gui RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()

# The examples keep their layout: plans name their parameter files and profiles their DBCs by
# relative paths, and the native IMU profile's DBC is ../../docs/nfbench-imu.dbc from it.
install(DIRECTORY examples/ DESTINATION ${CMAKE_INSTALL_DATADIR}/nfbench/examples)
install(FILES docs/nfbench-imu.dbc DESTINATION ${CMAKE_INSTALL_DATADIR}/nfbench/docs)
install(DIRECTORY hal/modbus/profiles/ DESTINATION ${CMAKE_INSTALL_DATADIR}/nfbench/register-profiles)
# README.md beside docs/, as in the checkout: the README's and the pages' links resolve, and every
# help text's document reference resolves under ${CMAKE_INSTALL_DOCDIR} (nf::bench::docRef).
install(FILES README.md packaging/copyright DESTINATION ${CMAKE_INSTALL_DOCDIR})
install(DIRECTORY docs/ DESTINATION ${CMAKE_INSTALL_DOCDIR}/docs)
install(FILES packaging/nfbench.desktop DESTINATION ${CMAKE_INSTALL_DATADIR}/applications)
install(FILES packaging/nfbench.svg DESTINATION ${CMAKE_INSTALL_DATADIR}/icons/hicolor/scalable/apps)
install(FILES packaging/lintian-overrides DESTINATION ${CMAKE_INSTALL_DATADIR}/lintian/overrides RENAME nfbench)

# Debian's changelog.gz (a native package's): the version and date of this build.
set(NF_MAINTAINER "nfbench maintainers <maintainers@nfbench.example.org>")
execute_process(COMMAND ${GIT_EXECUTABLE} log -1 --format=%aD WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
                OUTPUT_VARIABLE NF_CHANGELOG_DATE OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
if(NOT NF_CHANGELOG_DATE)
  string(TIMESTAMP NF_CHANGELOG_DATE "%a, %d %b %Y %H:%M:%S +0000" UTC)
endif()
if(NF_GIT_DESCRIBE)
  set(NF_GIT_DESCRIBE_OR_VERSION "git ${NF_GIT_DESCRIBE}")
else()
  set(NF_GIT_DESCRIBE_OR_VERSION "version ${PROJECT_VERSION}")
endif()
configure_file(packaging/changelog.in ${PROJECT_BINARY_DIR}/packaging/changelog @ONLY)
add_custom_command(OUTPUT ${PROJECT_BINARY_DIR}/packaging/changelog.gz
                   COMMAND gzip -9nkf ${PROJECT_BINARY_DIR}/packaging/changelog
                   DEPENDS ${PROJECT_BINARY_DIR}/packaging/changelog VERBATIM)
add_custom_target(nf_changelog ALL DEPENDS ${PROJECT_BINARY_DIR}/packaging/changelog.gz)
install(FILES ${PROJECT_BINARY_DIR}/packaging/changelog.gz DESTINATION ${CMAKE_INSTALL_DOCDIR})

# Bash completion, written by the programs themselves from their CLI11 definitions.
set(nf_completion_dir ${PROJECT_BINARY_DIR}/completion)
set(nf_completion_outputs ${nf_completion_dir}/nfbench)
set(nf_completion_commands COMMAND $<TARGET_FILE:nfbench> --bash-completion > ${nf_completion_dir}/nfbench)
set(nf_man_gui "")
if(TARGET nfbench-gui)
  list(APPEND nf_completion_outputs ${nf_completion_dir}/nfbench-gui)
  list(APPEND nf_completion_commands COMMAND $<TARGET_FILE:nfbench-gui> --bash-completion >
       ${nf_completion_dir}/nfbench-gui)
  set(nf_man_gui $<TARGET_FILE:nfbench-gui>)
endif()
add_custom_command(OUTPUT ${nf_completion_outputs} COMMAND ${CMAKE_COMMAND} -E make_directory ${nf_completion_dir}
                   ${nf_completion_commands} DEPENDS nfbench $<TARGET_NAME_IF_EXISTS:nfbench-gui>
                   COMMENT "Bash completion from the command-line definitions")
add_custom_target(nf_completion ALL DEPENDS ${nf_completion_outputs})
install(FILES ${nf_completion_outputs} DESTINATION ${CMAKE_INSTALL_DATADIR}/bash-completion/completions)

# Man pages from --help (cmake/NfManPages.cmake). help2man is a build dependency
# (scripts/install-deps.sh); without it there are no pages and the package refuses to build.
find_program(HELP2MAN help2man)
set(nf_man_dir ${PROJECT_BINARY_DIR}/man)
if(HELP2MAN)
  add_custom_command(
    OUTPUT ${nf_man_dir}/stamp
    COMMAND ${CMAKE_COMMAND} -DNFBENCH=$<TARGET_FILE:nfbench> -DNFBENCH_GUI=${nf_man_gui} -DHELP2MAN=${HELP2MAN}
            -DOUT_DIR=${nf_man_dir}/man1 -DVERSION=${NF_VERSION_FULL} -DDOC_ROOT=${NF_DOC_ROOT}
            -DEXAMPLES_DIR=${NF_EXAMPLES_DIR} -P ${PROJECT_SOURCE_DIR}/cmake/NfManPages.cmake
    COMMAND ${CMAKE_COMMAND} -E touch ${nf_man_dir}/stamp
    DEPENDS nfbench $<TARGET_NAME_IF_EXISTS:nfbench-gui> ${PROJECT_SOURCE_DIR}/cmake/NfManPages.cmake
    COMMENT "Man pages from --help (help2man)")
  add_custom_target(nf_man ALL DEPENDS ${nf_man_dir}/stamp)
  install(DIRECTORY ${nf_man_dir}/man1 DESTINATION ${CMAKE_INSTALL_MANDIR} FILES_MATCHING PATTERN "*.1.gz")
else()
  message(STATUS "help2man not found: no man pages (scripts/install-deps.sh installs it)")
endif()
# What scripts/package.sh builds before CPack runs.
add_custom_target(nf_package_files DEPENDS nfbench $<TARGET_NAME_IF_EXISTS:nfbench-gui> nf_changelog nf_completion
                                           $<TARGET_NAME_IF_EXISTS:nf_man>)

set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME nfbench)
set(CPACK_PACKAGE_VERSION ${NF_VERSION_FULL})
set(CPACK_PACKAGE_CONTACT "${NF_MAINTAINER}")
set(CPACK_DEBIAN_PACKAGE_MAINTAINER "${NF_MAINTAINER}")
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_PRIORITY optional)
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "hardware-in-the-loop test bench for IMU north-finding")
set(CPACK_PACKAGE_DESCRIPTION
    "nfbench runs north-finding (gyrocompassing) campaigns: an IMU on a Modbus\n"
    "turntable, read over CAN, aligned by four filters, every trial stored in\n"
    "SQLite and reported as RMS heading error per algorithm and azimuth.\n"
    "It includes the nfbench command-line tool, the nfbench-gui desktop app, the\n"
    "example campaigns and the manual.")
string(REPLACE ";" "" CPACK_PACKAGE_DESCRIPTION "${CPACK_PACKAGE_DESCRIPTION}")
# The runtime libraries from the binaries' own needs (dpkg-shlibdeps): nothing hand-listed, and
# nothing the tests alone need (GoogleTest, PostgreSQL's server, the peers) is pulled.
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_STRIP_FILES ON)
set(CPACK_INSTALL_DEFAULT_DIRECTORY_PERMISSIONS OWNER_READ OWNER_WRITE OWNER_EXECUTE GROUP_READ GROUP_EXECUTE
                                                WORLD_READ WORLD_EXECUTE)
include(CPack)
