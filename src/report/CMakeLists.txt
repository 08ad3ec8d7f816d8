# Report: the report model built from results, written as HTML (templates/) and PDF.
set(template_dir ${PROJECT_SOURCE_DIR}/templates)
set(embedded)
foreach(item "report.html.mustache;report_template" "report.css;report_css" "player.js;player_js")
  list(GET item 0 file)
  list(GET item 1 fn)
  set(out ${CMAKE_CURRENT_BINARY_DIR}/embedded_${fn}.cc)
  add_custom_command(
    OUTPUT ${out}
    COMMAND ${CMAKE_COMMAND} -DINPUT=${template_dir}/${file} -DOUTPUT=${out} -DHEADER=report/templates.h
            -DNAMESPACE=recoil::report -DFUNCTION=${fn} -P ${PROJECT_SOURCE_DIR}/cmake/embed_text.cmake
    DEPENDS ${template_dir}/${file} ${PROJECT_SOURCE_DIR}/cmake/embed_text.cmake
    COMMENT "Embedding templates/${file}"
    VERBATIM)
  list(APPEND embedded ${out})
endforeach()

# PDF writer of the report model (Cairo/Pango).
add_library(recoil_report_pdf pdf.cc)
target_link_libraries(recoil_report_pdf PUBLIC recoil_plot)

add_library(recoil_report build.cc figures.cc format.cc html.cc animation.cc compare.cc ${embedded})
target_link_libraries(recoil_report PUBLIC recoil_report_pdf recoil_results recoil_config recoil_plot recoil_scene)

# The diagnosis report (sim-to-real gap): the report model of an analysis::Diagnosis, written by
# the same HTML and PDF writers. Its own library, so the engineering report needs no analysis.
add_library(recoil_report_diagnosis diagnosis.cc)
target_link_libraries(recoil_report_diagnosis PUBLIC recoil_report recoil_analysis)

# The Monte Carlo report (recoil montecarlo / merge), on the same writers.
add_library(recoil_report_montecarlo montecarlo.cc)
target_link_libraries(recoil_report_montecarlo PUBLIC recoil_report recoil_analysis)
# The figures of `recoil sweep` (plot specs of analysis::SweepResult and its sensitivities).
add_library(recoil_report_sweep sweep_figures.cc)
target_link_libraries(recoil_report_sweep PUBLIC recoil_plot recoil_analysis)
