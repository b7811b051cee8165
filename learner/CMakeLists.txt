# buckrl-learner: the Learner class and its bookkeeping of actors (ActorTable) and of the
# indices it hands out (IndexAssigner).
add_library(buckrl_learner learner.cpp actor_table.cpp index_assigner.cpp)
target_include_directories(buckrl_learner PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(buckrl_learner PUBLIC buckrl_wire buckrl_process buckrl_security
  buckrl_train)

add_executable(buckrl-learner main.cpp)
target_link_libraries(buckrl-learner PRIVATE buckrl_learner CLI11::CLI11)

buckrl_test(learner_unit_test SOURCES actor_table_test.cpp index_assigner_test.cpp
  LIBS buckrl_learner)
