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
