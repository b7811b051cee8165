add_library(buckrl_eval scenario.cpp runner.cpp metrics.cpp report.cpp compare.cpp baselines.cpp tuner.cpp)
target_include_directories(buckrl_eval PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(buckrl_eval PUBLIC buckrl_sim buckrl_control buckrl_config_core nlohmann_json::nlohmann_json fmt::fmt NLopt::nlopt)

buckrl_test(eval_test SOURCES scenario_test.cpp metrics_test.cpp runner_test.cpp compare_test.cpp baselines_test.cpp report_test.cpp tuner_test.cpp platform_run_test.cpp LIBS buckrl_eval)
