add_library(buckrl_learner learner.cpp)
target_include_directories(buckrl_learner PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(buckrl_learner PUBLIC buckrl_service buckrl_train)

add_executable(buckrl-learner main.cpp)
target_link_libraries(buckrl-learner PRIVATE buckrl_learner CLI11::CLI11)
