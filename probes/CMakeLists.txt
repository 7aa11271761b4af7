# Probes and the kick detector: observers of a run (header templates over the dimension) and the event type.
add_library(kickscope_probes event.cpp)
target_include_directories(kickscope_probes PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>
                                                  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/kickscope>)
target_link_libraries(kickscope_probes PUBLIC kickscope_engine)
