add_library(buckrl_control controller.cpp pi.cpp plant_identifier.cpp smc.cpp toc.cpp)
target_include_directories(buckrl_control PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(buckrl_control PUBLIC buckrl_sim fmt::fmt)

buckrl_test(control_test SOURCES pi_test.cpp plant_identifier_test.cpp smc_test.cpp toc_test.cpp LIBS buckrl_control)
