# The controller registry: `-c NAME` to a controller, above every library that makes one.
add_library(buckrl_controllers registry.cpp)
target_include_directories(buckrl_controllers PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(buckrl_controllers PUBLIC buckrl_eval buckrl_train buckrl_codegen fmt::fmt)

buckrl_test(controllers_test SOURCES registry_test.cpp LIBS buckrl_controllers)
