add_library(buckrl_service wire.cpp process.cpp cli.cpp msg_json.cpp rate.cpp actor_table.cpp security.cpp index_assigner.cpp)
target_include_directories(buckrl_service PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(buckrl_service PUBLIC buckrl_transport buckrl_rl buckrl_config CLI11::CLI11 nlohmann_json::nlohmann_json fmt::fmt)

buckrl_test(service_unit_test SOURCES wire_test.cpp rate_test.cpp msg_json_test.cpp actor_table_test.cpp index_assigner_test.cpp LIBS buckrl_service)
