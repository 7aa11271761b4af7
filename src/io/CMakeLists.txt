# The I/O room: checkpoints, particle frames, the per-step series and JSON files, in HDF5, CSV and JSON.
add_library(kickscope_io atomic_file.cpp checkpoint_hdf5.cpp frames_hdf5.cpp output_path.cpp series_csv.cpp summary.cpp)
target_include_directories(kickscope_io PUBLIC ${HDF5_INCLUDE_DIRS})
target_link_libraries(kickscope_io PUBLIC kickscope_engine ${HDF5_LIBRARIES})
target_compile_definitions(kickscope_io PUBLIC ${HDF5_DEFINITIONS})
