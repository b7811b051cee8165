# The `buckrl` command: main.cpp registers the table of commands.cpp, one file per command in
# commands/; launcher (buckrl train's processes) and monitor (buckrl monitor) are its helpers.
add_executable(buckrl
  main.cpp commands.cpp launcher.cpp monitor.cpp progress.cpp
  commands/eval.cpp commands/train.cpp commands/robustness.cpp commands/tune.cpp
  commands/export.cpp commands/report.cpp commands/scenarios.cpp commands/plants.cpp
  commands/config.cpp commands/security.cpp commands/monitor.cpp)
target_include_directories(buckrl PRIVATE ${CMAKE_SOURCE_DIR})
target_link_libraries(buckrl PRIVATE buckrl_wire buckrl_process buckrl_security buckrl_train buckrl_eval buckrl_codegen
  buckrl_controllers buckrl_report CLI11::CLI11 fmt::fmt)
# `buckrl train` starts these two from its own directory.
add_dependencies(buckrl buckrl-learner buckrl-actor)

buckrl_test(progress_test SOURCES progress_test.cpp progress.cpp LIBS fmt::fmt)
target_include_directories(progress_test PRIVATE ${CMAKE_SOURCE_DIR})

add_subdirectory(python)
