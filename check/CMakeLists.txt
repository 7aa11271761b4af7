# kickscope check: the regression expectations of cases/regression/, run as the sweep runs its runs and
# judged against their bounds.
add_library(kickscope_check check.cpp)
target_include_directories(kickscope_check PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(kickscope_check PUBLIC kickscope_sweep kickscope_io kickscope_log)
