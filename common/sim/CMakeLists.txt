add_library(buckrl_sim
  plant.cpp schedule.cpp integrator.cpp simulator.cpp batched.cpp plant_sampler.cpp platform.cpp)
target_include_directories(buckrl_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(buckrl_sim
  PUBLIC buckrl_util Eigen3::Eigen fmt::fmt
  PRIVATE SUNDIALS::cvode_shared SUNDIALS::arkode_shared SUNDIALS::nvecserial_shared)

buckrl_test(sim_test
  SOURCES plant_test.cpp integrator_test.cpp simulator_test.cpp batched_test.cpp
          plant_sampler_test.cpp schedule_test.cpp platform_test.cpp
  LIBS buckrl_sim)
