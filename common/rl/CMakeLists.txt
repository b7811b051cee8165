add_library(buckrl_rl huge_alloc.cpp sum_tree.cpp replay.cpp critic.cpp mdp.cpp converter_env.cpp nstep.cpp collector.cpp rate_limiter.cpp learner_core.cpp dqn.cpp checkpoint.cpp policy.cpp)
target_include_directories(buckrl_rl PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(buckrl_rl PUBLIC buckrl_util buckrl_sim buckrl_control Eigen3::Eigen fmt::fmt Threads::Threads)

buckrl_test(rl_test
  SOURCES replay_test.cpp critic_test.cpp nstep_test.cpp collector_test.cpp rate_limiter_test.cpp learner_core_test.cpp dqn_test.cpp checkpoint_test.cpp mdp_test.cpp policy_test.cpp
  LIBS buckrl_rl)
