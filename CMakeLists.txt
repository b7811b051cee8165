cmake_minimum_required(VERSION 3.25)
# C is enabled because idlc emits C sources for the DDS types.
project(buckrl VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
# The libraries also link into the Python module (a shared object); without interposition
# calls between them stay direct, as in the executables.
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

option(BUCKRL_NATIVE "Compile for the build machine's CPU (-march=native)" OFF)
# A dropped Status (or any [[nodiscard]] result) is an error, not a warning.
add_compile_options(-Wall -Wextra -Wpedantic -Werror=unused-result -fno-semantic-interposition)
if(BUCKRL_NATIVE)
  add_compile_options(-march=native)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(SUNDIALS 6.4 REQUIRED)
find_package(CycloneDDS REQUIRED)
find_package(GTest REQUIRED)
find_package(benchmark REQUIRED)
find_package(CLI11 REQUIRED)
find_package(tomlplusplus REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(fmt REQUIRED)
find_package(NLopt REQUIRED)
find_package(Threads REQUIRED)

# Where scenario and config files live; the CLI also honours BUCKRL_DATA_DIR at run time.
set(BUCKRL_DATA_DIR "${CMAKE_SOURCE_DIR}/deploy")

enable_testing()
include(GoogleTest)

# Scratch files of every test (GoogleTest's TempDir() reads TEST_TMPDIR): inside the build
# tree, so a test run leaves nothing in /tmp; `./buckrl.sh test` empties it first.
set(BUCKRL_TEST_TMPDIR ${CMAKE_BINARY_DIR}/test-tmp)
file(MAKE_DIRECTORY ${BUCKRL_TEST_TMPDIR})

# buckrl_test(NAME SOURCES... LIBS ...): one GoogleTest executable registered with CTest.
function(buckrl_test name)
  cmake_parse_arguments(ARG "" "TIMEOUT" "SOURCES;LIBS;LABELS" ${ARGN})
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 600)
  endif()
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main)
  set(props TIMEOUT ${ARG_TIMEOUT} ENVIRONMENT "TEST_TMPDIR=${BUCKRL_TEST_TMPDIR}")
  if(ARG_LABELS)
    list(APPEND props LABELS ${ARG_LABELS})
  endif()
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES ${props})
endfunction()

add_subdirectory(idl)
add_subdirectory(common)
add_subdirectory(actor)
add_subdirectory(learner)
add_subdirectory(tools)
add_subdirectory(tests)
