# Reports: comparisons of many runs (report.json, report.md) and pictures of one run (kickscope render).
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
)
target_include_directories(kickscope_reports PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(kickscope_reports PUBLIC kickscope_io PRIVATE PkgConfig::CAIRO GIF::GIF)
# The matplotlib scripts run from the source tree, where the build finds them.
target_compile_definitions(kickscope_reports PRIVATE KICKSCOPE_PLOTS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/plots")
