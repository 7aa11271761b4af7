# The engine: the scene model and its validation, the state, kernels, materials, transfers, the stages,
# the schemes as stage lists and the executor that runs them. It links no I/O, probes, replay or reports.
add_library(kickscope_engine
  core/json_input.cpp
  scene/scene.cpp
  scene/scene_limits.cpp
  scene/scene_description.cpp
  state/state_hash.cpp
  simulation/simulation_2d.cpp
  simulation/simulation_3d.cpp
)
target_include_directories(kickscope_engine PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(kickscope_engine
  PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json fmt::fmt OpenMP::OpenMP_CXX PkgConfig::XXHASH kickscope_warnings)
target_compile_definitions(kickscope_engine PUBLIC KICKSCOPE_VERSION="${PROJECT_VERSION}")
