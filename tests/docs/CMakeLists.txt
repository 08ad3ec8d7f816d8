# The project's own documentation and install: generated pages equal what the binary prints,
# the JSON Schema validates the example configurations, and an install runs from anywhere.
set(check ${CMAKE_CURRENT_SOURCE_DIR}/compare_generated.cmake)
add_test(NAME docs_configuration_md_is_what_recoil_doc_config_prints
         COMMAND ${CMAKE_COMMAND} -DRECOIL=$<TARGET_FILE:recoil> -DWHAT=config
                 -DPAGE=${PROJECT_SOURCE_DIR}/docs/configuration.md -DOUT=${CMAKE_CURRENT_BINARY_DIR} -P ${check})
add_test(NAME docs_effects_md_is_what_recoil_doc_effects_prints
         COMMAND ${CMAKE_COMMAND} -DRECOIL=$<TARGET_FILE:recoil> -DWHAT=effects
                 -DPAGE=${PROJECT_SOURCE_DIR}/docs/effects.md -DOUT=${CMAKE_CURRENT_BINARY_DIR} -P ${check})

find_package(Python3 COMPONENTS Interpreter)
if(Python3_FOUND)
  file(GLOB report_configs ${PROJECT_SOURCE_DIR}/reports/*.toml)
  add_test(NAME schema_validates_every_report_configuration_and_rejects_bad_ones
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/validate_schema.py --recoil $<TARGET_FILE:recoil>
                   ${report_configs})
  add_test(NAME docs_links_point_to_existing_pages
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_links.py ${PROJECT_SOURCE_DIR}/docs
                   ${PROJECT_SOURCE_DIR}/README.md)
endif()

add_test(NAME install_into_a_temporary_prefix_runs_from_any_directory
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install_test.sh ${PROJECT_BINARY_DIR})
set_tests_properties(install_into_a_temporary_prefix_runs_from_any_directory PROPERTIES RUN_SERIAL ON)
