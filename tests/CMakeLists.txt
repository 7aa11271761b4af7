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
  test_hostile_input.cpp
  test_checkpoint_integrity.cpp
  test_background_writer.cpp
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

# Hostile input and faults, bounded in time: each fuzz target mutates its seeds for this many seconds, the
# fault test kills and resumes runs for this many.
set(KICKSCOPE_FUZZ_SECONDS 10 CACHE STRING "seconds each fuzz target runs in the test suite")
set(KICKSCOPE_FAULT_SECONDS 45 CACHE STRING "seconds the kill-and-resume test starts new cycles for")
add_executable(kickscope_fuzz fuzz/fuzz_inputs.cpp)
target_link_libraries(kickscope_fuzz PRIVATE kickscope_run kickscope_check)
target_compile_definitions(kickscope_fuzz PRIVATE KICKSCOPE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
foreach(target scene set matrix expectation checkpoint)
  add_test(NAME "fuzzed ${target} inputs are run or refused, never a crash, a hang or an unbounded allocation"
           COMMAND kickscope_fuzz ${target} ${KICKSCOPE_FUZZ_SECONDS})
  set_tests_properties("fuzzed ${target} inputs are run or refused, never a crash, a hang or an unbounded allocation"
                       PROPERTIES TIMEOUT 180 ENVIRONMENT "OMP_WAIT_POLICY=passive;OMP_NUM_THREADS=1")
endforeach()
add_test(NAME "a run killed at random moments and resumed ends with the straight run's hash, series and events"
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/fault/kill_resume.py $<TARGET_FILE:kickscope>
                 ${PROJECT_SOURCE_DIR} ${KICKSCOPE_FAULT_SECONDS})
set_tests_properties("a run killed at random moments and resumed ends with the straight run's hash, series and events"
                     PROPERTIES TIMEOUT 300 ENVIRONMENT "OMP_WAIT_POLICY=passive" COST 1000)  # started first
