# The logging room: one spdlog logger for every command's diagnostics, the log files of runs and replays,
# and the warnings counted by kind. It uses no other layer.
add_library(kickscope_log log.cpp)
target_include_directories(kickscope_log PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/src>
                                               $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/kickscope>)
target_link_libraries(kickscope_log PUBLIC spdlog::spdlog PRIVATE $<BUILD_INTERFACE:kickscope_warnings>)
