# Configuration: TOML and CSV -> validated plain structs, every error with file:line.
# The embedded default is reports/p64.toml itself, turned into a C++ raw string literal in
# the build tree at build time, so the two can never differ.
set(default_toml ${PROJECT_SOURCE_DIR}/reports/p64.toml)
set(embedded_cc ${CMAKE_CURRENT_BINARY_DIR}/embedded_default.cc)
add_custom_command(
  OUTPUT ${embedded_cc}
  COMMAND ${CMAKE_COMMAND} -DINPUT=${default_toml} -DOUTPUT=${embedded_cc}
          -DHEADER=config/loader.h -DNAMESPACE=recoil::config -DFUNCTION=default_config_text
          -DDELIMITER=p64_toml -P ${PROJECT_SOURCE_DIR}/cmake/embed_text.cmake
  DEPENDS ${default_toml} ${PROJECT_SOURCE_DIR}/cmake/embed_text.cmake
  COMMENT "Embedding reports/p64.toml"
  VERBATIM)

add_library(recoil_config schema.cc input_file.cc loader.cc toml_writer.cc measurement.cc model.cc ${embedded_cc})
target_link_libraries(recoil_config PUBLIC recoil_common recoil_model PRIVATE tomlplusplus::tomlplusplus)
