# Replay of a run's window from its checkpoints: hash checks, deep traces (trace.h5) and what-if variants.
add_library(kickscope_replay replay.cpp trace_hdf5.cpp trace_xdmf.cpp)
target_include_directories(kickscope_replay PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>
                                                  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/kickscope>)
target_link_libraries(kickscope_replay PUBLIC kickscope_run kickscope_io kickscope_probes kickscope_log)
