# `cmake --install build --prefix P`: bin/recoil, the man pages and the bash completion (both
# generated at build time by the program itself from its CLI help text), the example
# configurations and scripts, the documentation, and the Python module when it is built.
# The binary embeds its default configuration and templates: it works from any directory.
include(GNUInstallDirs)

set(RECOIL_MAN_DIR ${PROJECT_BINARY_DIR}/man)
set(RECOIL_COMPLETION ${PROJECT_BINARY_DIR}/completion/recoil)
add_custom_command(
  OUTPUT ${RECOIL_MAN_DIR}/recoil.1 ${RECOIL_COMPLETION}
  COMMAND ${CMAKE_COMMAND} -E rm -rf ${RECOIL_MAN_DIR}
  COMMAND recoil doc man ${RECOIL_MAN_DIR}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${PROJECT_BINARY_DIR}/completion
  COMMAND recoil doc completion > ${RECOIL_COMPLETION}
  DEPENDS recoil
  COMMENT "man pages and bash completion from the CLI's help text")
add_custom_target(recoil_man ALL DEPENDS ${RECOIL_MAN_DIR}/recoil.1 ${RECOIL_COMPLETION})

install(TARGETS recoil RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY ${RECOIL_MAN_DIR}/ DESTINATION ${CMAKE_INSTALL_MANDIR}/man1 FILES_MATCHING PATTERN "*.1")
install(FILES ${RECOIL_COMPLETION} DESTINATION ${CMAKE_INSTALL_DATADIR}/bash-completion/completions)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/reports/ DESTINATION ${CMAKE_INSTALL_DATADIR}/recoil/examples
        FILES_MATCHING PATTERN "*.toml" PATTERN "out" EXCLUDE)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/examples/ DESTINATION ${CMAKE_INSTALL_DATADIR}/recoil/examples)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/docs/ DESTINATION ${CMAKE_INSTALL_DOCDIR})
install(FILES ${PROJECT_SOURCE_DIR}/README.md DESTINATION ${CMAKE_INSTALL_DOCDIR} RENAME README.project.md)
if(TARGET recoil_python)
  install(TARGETS recoil_python LIBRARY DESTINATION lib/python3/dist-packages/recoil)
  install(FILES ${PROJECT_SOURCE_DIR}/python/recoil/__init__.py ${PROJECT_SOURCE_DIR}/python/recoil/_errors.py
          DESTINATION lib/python3/dist-packages/recoil)
endif()
