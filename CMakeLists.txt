cmake_minimum_required(VERSION 3.25)
# C is enabled because find_package(HDF5) probes the C library.
project(kickscope VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

option(KICKSCOPE_SANITIZE "Build with address and undefined-behaviour sanitizers" OFF)
option(KICKSCOPE_NATIVE "Optimise for the build machine's CPU" OFF)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(HDF5 REQUIRED COMPONENTS C CXX)
find_package(nlohmann_json 3 REQUIRED)
find_package(fmt REQUIRED)
find_package(spdlog REQUIRED)
find_package(CLI11 REQUIRED)
find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(Threads REQUIRED)
# MPI is used by `kickscope sweep --mpi` only; kickscope runs without mpirun otherwise.
find_package(MPI REQUIRED COMPONENTS C)
find_package(PkgConfig REQUIRED)
pkg_check_modules(XXHASH REQUIRED IMPORTED_TARGET libxxhash)
include(GNUInstallDirs)  # the installed headers' folder, for the libraries' include paths

add_library(kickscope_warnings INTERFACE)
target_compile_options(kickscope_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wno-unknown-pragmas)
# Bit-determinism: no fused multiply-add contraction that could differ between code paths.
target_compile_options(kickscope_warnings INTERFACE -ffp-contract=off)
if(KICKSCOPE_NATIVE)
  target_compile_options(kickscope_warnings INTERFACE -march=native)
endif()
if(KICKSCOPE_SANITIZE)
  target_compile_options(kickscope_warnings INTERFACE -fsanitize=address,undefined -fno-omit-frame-pointer)
  target_link_options(kickscope_warnings INTERFACE -fsanitize=address,undefined)
endif()

add_subdirectory(src)
add_subdirectory(probes)
add_subdirectory(replay)
add_subdirectory(reports)
add_subdirectory(sweep)
add_subdirectory(check)
add_subdirectory(bench)

include(CTest)
if(BUILD_TESTING)
  find_package(Catch2 2 REQUIRED)
  add_subdirectory(tests)
endif()

# The CMake package: `cmake --install build [--prefix P]` installs the libraries a program of its own
# needs (engine, probes, log; io, run and replay with HDF5) with their headers under include/kickscope/,
# so that find_package(kickscope) and target_link_libraries(app kickscope::run) work
# (examples/custom_probe/).
include(CMakePackageConfigHelpers)
set(KICKSCOPE_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/kickscope)
foreach(layer engine probes log io run replay)
  set_target_properties(kickscope_${layer} PROPERTIES EXPORT_NAME ${layer})
endforeach()
install(TARGETS kickscope_engine kickscope_probes kickscope_log EXPORT kickscopeCore)
install(TARGETS kickscope_io kickscope_run kickscope_replay EXPORT kickscopeFiles)
install(EXPORT kickscopeCore NAMESPACE kickscope:: FILE kickscopeCoreTargets.cmake DESTINATION ${KICKSCOPE_CMAKE_DIR})
install(EXPORT kickscopeFiles NAMESPACE kickscope:: FILE kickscopeFilesTargets.cmake
        DESTINATION ${KICKSCOPE_CMAKE_DIR})
foreach(folder src/engine src/io src/log src/run probes replay)
  install(DIRECTORY ${folder} DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/kickscope FILES_MATCHING PATTERN "*.h")
endforeach()
configure_package_config_file(cmake/kickscopeConfig.cmake.in ${CMAKE_BINARY_DIR}/kickscopeConfig.cmake
                              INSTALL_DESTINATION ${KICKSCOPE_CMAKE_DIR})
write_basic_package_version_file(${CMAKE_BINARY_DIR}/kickscopeConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_BINARY_DIR}/kickscopeConfig.cmake ${CMAKE_BINARY_DIR}/kickscopeConfigVersion.cmake
        DESTINATION ${KICKSCOPE_CMAKE_DIR})
