# kickscope sweep: matrices of variants run as child processes, locally or under MPI, and their index.
add_library(kickscope_sweep sweep_matrix.cpp run_process.cpp sweep_index.cpp sweep_local.cpp sweep_mpi.cpp
  sweep_finish.cpp)
target_include_directories(kickscope_sweep PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(kickscope_sweep PUBLIC kickscope_engine PRIVATE kickscope_reports MPI::MPI_C)
# The C API only: OpenMPI's deprecated C++ bindings would otherwise come with mpi.h.
target_compile_definitions(kickscope_sweep PRIVATE OMPI_SKIP_MPICXX MPICH_SKIP_MPICXX)
