add_library(buckrl_config toml_reader.cpp loaders.cpp run_config.cpp)
target_compile_definitions(buckrl_config PRIVATE BUCKRL_DATA_DIR="${BUCKRL_DATA_DIR}")
target_include_directories(buckrl_config PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(buckrl_config PUBLIC tomlplusplus::tomlplusplus buckrl_sim buckrl_control buckrl_rl fmt::fmt)

buckrl_test(config_test SOURCES toml_reader_test.cpp run_config_test.cpp LIBS buckrl_config)
target_compile_definitions(config_test PRIVATE BUCKRL_DATA_DIR="${BUCKRL_DATA_DIR}")
