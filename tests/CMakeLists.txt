# Tests of the real binaries, run as separate processes. Unit tests sit beside their components.
buckrl_test(cli_test SOURCES cli_test.cpp LIBS nlohmann_json::nlohmann_json LABELS integration)
target_compile_definitions(cli_test PRIVATE BUCKRL_BIN="$<TARGET_FILE:buckrl>"
  BUCKRL_DATA_DIR="${BUCKRL_DATA_DIR}")
add_dependencies(cli_test buckrl)

add_executable(buckrl-bench bench/main.cpp bench/sim_bench.cpp bench/rl_bench.cpp)
target_link_libraries(buckrl-bench PRIVATE buckrl_eval buckrl_rl benchmark::benchmark fmt::fmt)
# The hand kernel is built with the batched kernel's flags (common/sim/CMakeLists.txt).
set_source_files_properties(bench/sim_bench.cpp PROPERTIES COMPILE_OPTIONS -fno-trapping-math)

# A stranger's participant for the security tests.
add_executable(buckrl-forge forge.cpp)
target_link_libraries(buckrl-forge PRIVATE buckrl_wire buckrl_process buckrl_security CLI11::CLI11 fmt::fmt)

# Real learner and actor processes over Cyclone DDS on loopback.
buckrl_test(service_test SOURCES service_test.cpp LIBS buckrl_wire buckrl_process buckrl_security buckrl_train buckrl_actor LABELS integration TIMEOUT 900)
target_compile_definitions(service_test PRIVATE BUCKRL_BIN="$<TARGET_FILE:buckrl>"
  BUCKRL_LEARNER="$<TARGET_FILE:buckrl-learner>" BUCKRL_ACTOR="$<TARGET_FILE:buckrl-actor>"
  BUCKRL_FORGE="$<TARGET_FILE:buckrl-forge>")
add_dependencies(service_test buckrl buckrl-learner buckrl-actor buckrl-forge)

add_executable(buckrl-bench-transport bench/transport_bench.cpp)
target_link_libraries(buckrl-bench-transport PRIVATE buckrl_wire buckrl_process buckrl_security fmt::fmt)

# The issue's training target end to end: the real `buckrl train`, timed and scored.
add_executable(buckrl-bench-train bench/train_bench.cpp)
target_link_libraries(buckrl-bench-train PRIVATE buckrl_train buckrl_eval fmt::fmt)
target_compile_definitions(buckrl-bench-train PRIVATE BUCKRL_BIN="$<TARGET_FILE:buckrl>")
add_dependencies(buckrl-bench-train buckrl buckrl-learner buckrl-actor)

# docker-compose for real: a private Docker engine under build/docker, the image built from this
# tree, a short compose training run. Alone (RUN_SERIAL): it loads both cores for minutes, and
# the timing-sensitive service tests must not share them. 77 = skipped where Docker cannot run.
add_test(NAME Docker.ComposeTrainingRunEndsWithABestCheckpointOnTheHost
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/docker/compose_test.sh ${CMAKE_SOURCE_DIR}
    ${CMAKE_BINARY_DIR}/docker $<TARGET_FILE_DIR:buckrl>)
set_tests_properties(Docker.ComposeTrainingRunEndsWithABestCheckpointOnTheHost PROPERTIES
  LABELS docker RUN_SERIAL TRUE SKIP_RETURN_CODE 77 TIMEOUT 1500)

# Many actors across network-namespace hosts: discovery, ingest, updates, egress (needs root).
add_executable(buckrl-bench-scale bench/scale_bench.cpp)
target_link_libraries(buckrl-bench-scale PRIVATE buckrl_wire buckrl_process buckrl_security CLI11::CLI11 fmt::fmt)
add_dependencies(buckrl-bench-scale buckrl-learner buckrl-actor)

# The code's shape: no function over 80 lines outside tests, and clang-format clean. Their
# tools come with `./buckrl.sh test` (the test package group); a build without them (the
# docker image's) has no lint tests.
find_package(Python3 COMPONENTS Interpreter)
find_program(BUCKRL_CLANG_FORMAT clang-format)
if(Python3_Interpreter_FOUND AND BUCKRL_CLANG_FORMAT)
  add_test(NAME Lint.NoFunctionOver80LinesOutsideTests
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/lint/function_length.py
      --exclude-tests ${CMAKE_SOURCE_DIR}/actor ${CMAKE_SOURCE_DIR}/learner
      ${CMAKE_SOURCE_DIR}/common ${CMAKE_SOURCE_DIR}/tools)
  add_test(NAME Lint.ClangFormatClean
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/lint/format.sh ${CMAKE_SOURCE_DIR})
  # The checker itself finds a long function (and a short one passes), so it can fail.
  string(REPEAT "  x += 1;\n" 85 body)
  file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/lint-fixture/long.cpp
    "namespace n {\nint short_one(int x) { return x; }\nint long_one(int x) {\n${body}  return x;\n}\n}\n")
  add_test(NAME Lint.TheLengthCheckFindsALongFunction
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/lint/function_length.py
      ${CMAKE_CURRENT_BINARY_DIR}/lint-fixture)
  set_tests_properties(Lint.TheLengthCheckFindsALongFunction PROPERTIES
    PASS_REGULAR_EXPRESSION "long.cpp:3: long_one is 88 lines" FAIL_REGULAR_EXPRESSION "short_one")
  set_tests_properties(Lint.NoFunctionOver80LinesOutsideTests Lint.ClangFormatClean
    Lint.TheLengthCheckFindsALongFunction PROPERTIES LABELS lint)
else()
  message(STATUS "python3 or clang-format missing: no lint tests (./buckrl.sh test installs them)")
endif()

# `import buckrl` against the C++ environment (driven by buckrl-env-reference with the same
# actions) and the CLI; the example that learns with numpy alone. Debian's interpreter, the
# one the module is built for.
add_executable(buckrl-env-reference python/env_reference.cpp)
target_link_libraries(buckrl-env-reference PRIVATE buckrl_rl buckrl_config)
if(TARGET buckrl_python)
  set(python_env "PYTHONPATH=${CMAKE_BINARY_DIR}/python" "BUCKRL_BIN=$<TARGET_FILE:buckrl>"
      "BUCKRL_ENV_REFERENCE=$<TARGET_FILE:buckrl-env-reference>")
  add_test(NAME Python.Module COMMAND /usr/bin/python3 -m unittest -v test_buckrl
           WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/python)
  add_test(NAME Python.ExampleLearnsAndBeatsItsStart
           COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/examples/random_search_duty.py --quick)
  set_tests_properties(Python.Module Python.ExampleLearnsAndBeatsItsStart PROPERTIES
                       LABELS python ENVIRONMENT "${python_env}" TIMEOUT 600)
endif()
