# The command line: every command, and the exit codes of every layer's errors.
add_executable(kickscope main.cpp)
target_link_libraries(kickscope PRIVATE kickscope_run kickscope_replay kickscope_reports kickscope_sweep
                      kickscope_check CLI11::CLI11)
