add_executable(buckrl main.cpp launcher.cpp monitor.cpp export_command.cpp)
target_include_directories(buckrl PRIVATE ${CMAKE_SOURCE_DIR})
target_link_libraries(buckrl PRIVATE buckrl_service buckrl_train buckrl_eval buckrl_codegen buckrl_report CLI11::CLI11 fmt::fmt)
# `buckrl train` starts these two from its own directory.
add_dependencies(buckrl buckrl-learner buckrl-actor)
