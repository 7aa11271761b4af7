# kickscope sweep: matrices of variants run as child processes of the kickscope binary, locally or under
# MPI, their index, and the comparison report at the end.
add_library(kickscope_sweep sweep_matrix.cpp run_process.cpp sweep_index.cpp sweep_local.cpp sweep_mpi.cpp
  sweep_finish.cpp)
target_include_directories(kickscope_sweep PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(kickscope_sweep PUBLIC kickscope_engine kickscope_io kickscope_log PRIVATE kickscope_reports MPI::MPI_C)
# The C API only: OpenMPI's deprecated C++ bindings would otherwise come with mpi.h.
target_compile_definitions(kickscope_sweep PRIVATE OMPI_SKIP_MPICXX MPICH_SKIP_MPICXX)
