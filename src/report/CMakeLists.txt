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

# PDF writer of the report model (Cairo/Pango): linked into the plot module and into its tests.
add_library(recoil_report_pdf pdf.cc)
target_link_libraries(recoil_report_pdf PUBLIC recoil_plot)

# The plot module (plot_module.h): every function that calls Cairo or Pango (recoil_plot and
# recoil_report_pdf) in one shared object, loaded on the first figure or PDF; and its front,
# recoil_plot_front, the forwarders of plot::write_png/svg/pdf and report::write_pdf that the
# program links instead (so it maps no Cairo, Pango or fontconfig at start-up).
add_library(recoil_plot_module MODULE plot_module.cc)
target_link_libraries(recoil_plot_module PRIVATE recoil_report_pdf recoil_plot recoil_common)
add_library(recoil_plot_front plot_front.cc)
target_link_libraries(recoil_plot_front PUBLIC recoil_flags PRIVATE recoil_common)
recoil_run_time_module(recoil_plot_module FRONT recoil_plot_front PREFIX RECOIL_PLOT_MODULE)

add_library(recoil_report build.cc action.cc figures.cc format.cc html.cc animation.cc compare.cc ${embedded})
target_link_libraries(recoil_report PUBLIC recoil_plot_front recoil_results recoil_config recoil_scene)

# The diagnosis report (sim-to-real gap): the report model of an analysis::Diagnosis, written by
# the same HTML and PDF writers. Its own library, so the engineering report needs no analysis.
add_library(recoil_report_diagnosis diagnosis.cc)
target_link_libraries(recoil_report_diagnosis PUBLIC recoil_report recoil_analysis)

# The Monte Carlo report (recoil montecarlo / merge), on the same writers.
add_library(recoil_report_montecarlo montecarlo.cc)
target_link_libraries(recoil_report_montecarlo PUBLIC recoil_report recoil_analysis)
# The figures of `recoil sweep` (plot specs of analysis::SweepResult and its sensitivities).
add_library(recoil_report_sweep sweep_figures.cc)
target_link_libraries(recoil_report_sweep PUBLIC recoil_analysis)
