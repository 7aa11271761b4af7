add_library(kickscope_engine
  scene/scene.cpp
  core/state_hash.cpp
  io/series_csv.cpp
  io/frames_hdf5.cpp
  io/summary.cpp
  io/checkpoint_hdf5.cpp
  stepper/simulation_2d.cpp
  stepper/simulation_3d.cpp
)
target_include_directories(kickscope_engine PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${HDF5_INCLUDE_DIRS})
target_link_libraries(kickscope_engine
  PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json fmt::fmt OpenMP::OpenMP_CXX
         ${HDF5_LIBRARIES} PkgConfig::XXHASH kickscope_warnings)
target_compile_definitions(kickscope_engine PUBLIC KICKSCOPE_VERSION="${PROJECT_VERSION}" ${HDF5_DEFINITIONS})

# The run loop: the engine with its observers (probes/) and the output files.
add_library(kickscope_run run/run_case.cpp)
target_link_libraries(kickscope_run PUBLIC kickscope_engine kickscope_probes)

add_executable(kickscope cli/main.cpp)
target_link_libraries(kickscope PRIVATE kickscope_replay kickscope_reports kickscope_sweep kickscope_check CLI11::CLI11)
