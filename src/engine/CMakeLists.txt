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
target_include_directories(kickscope_engine PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/src>
                                                  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/kickscope>)
target_compile_features(kickscope_engine PUBLIC cxx_std_20)
target_link_libraries(kickscope_engine
  PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json fmt::fmt OpenMP::OpenMP_CXX PkgConfig::XXHASH
         $<BUILD_INTERFACE:kickscope_warnings>)
target_compile_definitions(kickscope_engine PUBLIC KICKSCOPE_VERSION="${PROJECT_VERSION}")
# xxHash3's AVX2 and AVX-512 loops for the state hash, each in a file of its own, called only where the
# CPU has the instructions.
if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$")
  target_sources(kickscope_engine PRIVATE state/xxh3_avx2.cpp state/xxh3_avx512.cpp)
  set_source_files_properties(state/xxh3_avx2.cpp PROPERTIES COMPILE_OPTIONS -mavx2)
  # GCC 12 warns of its own avx512fintrin.h: the self-initialised _mm512_undefined_* values (GCC bug 105593).
  set_source_files_properties(state/xxh3_avx512.cpp PROPERTIES
                              COMPILE_OPTIONS "-mavx512f;-Wno-uninitialized;-Wno-maybe-uninitialized")
  target_compile_definitions(kickscope_engine PRIVATE KICKSCOPE_XXH3_X86)
endif()
