add_executable(buckrl main.cpp)
target_link_libraries(buckrl PRIVATE buckrl_train buckrl_eval CLI11::CLI11 fmt::fmt)
