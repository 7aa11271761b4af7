include(Catch)
add_executable(kickscope_tests
  test_main.cpp
  test_scene.cpp
  test_io.cpp
  test_kernels.cpp
  test_materials.cpp
  test_transfers.cpp
  test_packing.cpp
  test_cell_averaged_j.cpp
  test_time_step.cpp
  test_still_water.cpp
  test_column_oscillation.cpp
  test_determinism.cpp
  test_cli.cpp
  test_probes.cpp
  test_kick_detection.cpp
  test_checkpoint.cpp
  test_replay.cpp
  test_trace.cpp
  test_metrics.cpp
  test_sweep.cpp
  test_report.cpp
  test_render.cpp
  test_check.cpp
  test_shares.cpp
  test_reference_stepper.cpp
  test_stages.cpp
  test_implicit_pressure.cpp
)
target_link_libraries(kickscope_tests PRIVATE kickscope_run kickscope_replay kickscope_reports kickscope_sweep kickscope_check
                      Catch2::Catch2)
target_compile_definitions(kickscope_tests PRIVATE
  KICKSCOPE_SOURCE_DIR="${PROJECT_SOURCE_DIR}" KICKSCOPE_BINARY="$<TARGET_FILE:kickscope>"
  KICKSCOPE_MPIEXEC="${MPIEXEC_EXECUTABLE}")
add_dependencies(kickscope_tests kickscope)
# Tests run side by side (ctest -j): threads that spin while waiting would steal each other's cores.
catch_discover_tests(kickscope_tests PROPERTIES ENVIRONMENT "OMP_WAIT_POLICY=passive")
find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_test(NAME "the layers include only the layers below them"
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/layers/check_layers.py ${PROJECT_SOURCE_DIR})
# The checks beside the Catch2 tests, each a script over the real binary (exit 77: skipped, with the reason
# in its output, where the viewer it needs is missing): ParaView's readers on the XDMF files, report.html in
# headless Chromium, and the CMake package from outside the tree.
add_test(NAME "ParaView reads frames.xdmf, a checkpoint's and the trace's XDMF as their HDF5 files hold"
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/paraview/run.sh $<TARGET_FILE:kickscope>
                 ${CMAKE_CURRENT_BINARY_DIR}/paraview-check)
add_test(NAME "report.html in headless Chromium: a row per run, sorting, the pictures, a screenshot"
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/report_html/check_report_html.py
                 $<TARGET_FILE:kickscope> ${CMAKE_CURRENT_BINARY_DIR}/report-html-check)
add_test(NAME "the installed CMake package builds and runs examples/custom_probe"
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/package/check_package.sh ${PROJECT_BINARY_DIR}
                 $<TARGET_FILE:kickscope> ${CMAKE_CURRENT_BINARY_DIR}/package-check)
set_tests_properties("ParaView reads frames.xdmf, a checkpoint's and the trace's XDMF as their HDF5 files hold"
                     "report.html in headless Chromium: a row per run, sorting, the pictures, a screenshot"
                     PROPERTIES SKIP_RETURN_CODE 77 ENVIRONMENT "OMP_WAIT_POLICY=passive")
