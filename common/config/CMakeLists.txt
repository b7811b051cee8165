# The leaf: TOML reading, the plant and PI sections, overrides and data paths. It knows sim and
# control only, so eval can read scenarios and controller files without the learning code.
add_library(buckrl_config_core toml_reader.cpp loaders.cpp paths.cpp overrides.cpp schema.cpp)
target_compile_definitions(buckrl_config_core PRIVATE BUCKRL_DATA_DIR="${BUCKRL_DATA_DIR}")
target_include_directories(buckrl_config_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(buckrl_config_core
  PUBLIC tomlplusplus::tomlplusplus buckrl_util buckrl_sim buckrl_control fmt::fmt)

# The run config above it: the learning sections, the resolved writer and the MDP fingerprint.
add_library(buckrl_config run_config.cpp)
target_include_directories(buckrl_config PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(buckrl_config PUBLIC buckrl_config_core buckrl_rl buckrl_util fmt::fmt)

buckrl_test(config_core_test SOURCES toml_reader_test.cpp overrides_test.cpp schema_test.cpp LIBS buckrl_config_core)
buckrl_test(config_test SOURCES run_config_test.cpp LIBS buckrl_config)
target_compile_definitions(config_test PRIVATE BUCKRL_DATA_DIR="${BUCKRL_DATA_DIR}")
