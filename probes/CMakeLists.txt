# Probes and the kick detector: observers of a run (header templates over the dimension) and the event type.
add_library(kickscope_probes event.cpp)
target_include_directories(kickscope_probes PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(kickscope_probes PUBLIC kickscope_engine)
