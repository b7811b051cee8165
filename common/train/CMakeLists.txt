add_library(buckrl_train trainer.cpp policy_io.cpp selector.cpp run_folder.cpp)
target_include_directories(buckrl_train PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(buckrl_train PUBLIC buckrl_rl buckrl_config buckrl_eval fmt::fmt)

buckrl_test(train_test SOURCES trainer_test.cpp run_folder_test.cpp LIBS buckrl_train)
# Trains for about a minute: labelled so `ctest -L slow` / `-LE slow` can pick or skip it.
buckrl_test(learning_slow_test SOURCES learning_slow_test.cpp LIBS buckrl_train LABELS slow TIMEOUT 1200)
