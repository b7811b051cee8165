# What every buckrl process shares: service options and their CLI, one exit-code mapping
# (run_guarded), signals, spawning children with logs, counting failed publications.
add_library(buckrl_process process.cpp cli.cpp)
target_include_directories(buckrl_process PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(buckrl_process PUBLIC buckrl_transport buckrl_rl buckrl_config CLI11::CLI11
  fmt::fmt)
