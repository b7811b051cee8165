add_library(buckrl_sim
  plant.cpp schedule.cpp integrator.cpp simulator.cpp batched.cpp plant_sampler.cpp platform.cpp)
# The batched kernel's fused lane loop vectorizes only where GCC may if-convert floating-point
# compares (no code here reads FP exception flags); the benchmark's hand kernel gets the same.
set_source_files_properties(batched.cpp PROPERTIES COMPILE_OPTIONS -fno-trapping-math)
target_include_directories(buckrl_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(buckrl_sim
  PUBLIC buckrl_util Eigen3::Eigen fmt::fmt
  PRIVATE SUNDIALS::cvode_shared SUNDIALS::arkode_shared SUNDIALS::nvecserial_shared)

buckrl_test(sim_test
  SOURCES plant_test.cpp integrator_test.cpp simulator_test.cpp batched_test.cpp
          plant_sampler_test.cpp schedule_test.cpp platform_test.cpp
  LIBS buckrl_sim)
