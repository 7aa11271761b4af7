# A program of its own against the installed kickscope package: a probe written here, attached to a run.
#   cmake --install build --prefix ~/kickscope            (in kickscope's tree)
#   cmake -S examples/custom_probe -B probe-build -DCMAKE_PREFIX_PATH=~/kickscope && cmake --build probe-build
cmake_minimum_required(VERSION 3.25)
# C as well as C++: HDF5's CMake module, which the package's io library brings along, probes its C library.
project(kickscope_custom_probe LANGUAGES C CXX)

find_package(kickscope 0.1 REQUIRED COMPONENTS run probes)
add_executable(vorticity_run vorticity_run.cpp)
target_link_libraries(vorticity_run PRIVATE kickscope::run kickscope::probes)
