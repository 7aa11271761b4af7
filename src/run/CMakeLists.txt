# Running a case: the engine with its observers (probes/) and its output files (io). The one place that
# wires a run together; replay, the benchmarks and the command line reuse it.
add_library(kickscope_run run_case.cpp run_summary.cpp event_file.cpp event_lines.cpp stage_plan.cpp
                          background_writer.cpp)
target_link_libraries(kickscope_run PUBLIC kickscope_engine kickscope_io kickscope_probes kickscope_log Threads::Threads)
