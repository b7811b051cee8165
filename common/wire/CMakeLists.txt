# The messages on the DDS topics: learning-core data <-> IDL samples (batches, weights), their
# validation and MDP bounds, and their JSON for `buckrl monitor echo`.
add_library(buckrl_wire wire.cpp msg_json.cpp)
target_include_directories(buckrl_wire PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(buckrl_wire PUBLIC buckrl_transport buckrl_rl buckrl_config
  nlohmann_json::nlohmann_json fmt::fmt)

buckrl_test(wire_test SOURCES wire_test.cpp msg_json_test.cpp LIBS buckrl_wire)
