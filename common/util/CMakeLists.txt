# Small header-only utilities below every other folder.
add_library(buckrl_util INTERFACE)
target_include_directories(buckrl_util INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/..)

buckrl_test(util_test SOURCES fnv1a_test.cpp seeds_test.cpp status_test.cpp LIBS buckrl_util)
