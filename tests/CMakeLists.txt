# Tests of the real binaries, run as separate processes. Unit tests sit beside their components.
buckrl_test(cli_test SOURCES cli_test.cpp LIBS nlohmann_json::nlohmann_json LABELS integration)
target_compile_definitions(cli_test PRIVATE BUCKRL_BIN="$<TARGET_FILE:buckrl>")
add_dependencies(cli_test buckrl)

add_executable(buckrl-bench bench/main.cpp bench/sim_bench.cpp bench/rl_bench.cpp)
target_link_libraries(buckrl-bench PRIVATE buckrl_eval buckrl_rl benchmark::benchmark fmt::fmt)
