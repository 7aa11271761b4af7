# The I/O room: checkpoints, particle frames, the per-step series and JSON files, in HDF5, CSV and JSON.
add_library(kickscope_io atomic_file.cpp checkpoint_hdf5.cpp checkpoint_xdmf.cpp frames_hdf5.cpp output_path.cpp
            series_csv.cpp summary.cpp xdmf.cpp)
target_link_libraries(kickscope_io PUBLIC kickscope_engine hdf5::hdf5_cpp hdf5::hdf5)
