add_library(buckrl_train trainer.cpp policy_io.cpp)
target_include_directories(buckrl_train PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(buckrl_train PUBLIC buckrl_rl buckrl_config buckrl_eval fmt::fmt)
