# Reports: comparisons of many runs (report.json, report.md, report.html) and pictures of one run (kickscope render).
# They read run folders and frames (io); nothing here feeds back into a run.
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo)
find_package(GIF 5 REQUIRED)
add_library(kickscope_reports
  run_folders.cpp
  metric_table.cpp
  compare.cpp
  python_plots.cpp
  frame_picture.cpp
  gif_writer.cpp
  render.cpp
  report_html.cpp
)
target_include_directories(kickscope_reports PUBLIC ${PROJECT_SOURCE_DIR})
# report.html's page goes into the library as a string: the binary writes it wherever it runs.
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/html/report.html KICKSCOPE_REPORT_PAGE)
configure_file(html/report_html_page.h.in ${CMAKE_CURRENT_BINARY_DIR}/generated/reports/report_html_page.h @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS html/report.html)
target_include_directories(kickscope_reports PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(kickscope_reports PUBLIC kickscope_io PRIVATE PkgConfig::CAIRO GIF::GIF)
# The matplotlib scripts run from the source tree, where the build finds them.
target_compile_definitions(kickscope_reports PRIVATE KICKSCOPE_PLOTS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/plots")
