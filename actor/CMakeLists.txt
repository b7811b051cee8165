# buckrl-actor: the Actor class (collector -> batch -> write) and its throttle.
add_library(buckrl_actor actor.cpp rate.cpp)
target_include_directories(buckrl_actor PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(buckrl_actor PUBLIC buckrl_wire buckrl_process buckrl_security)

add_executable(buckrl-actor main.cpp)
target_link_libraries(buckrl-actor PRIVATE buckrl_actor CLI11::CLI11)

buckrl_test(actor_unit_test SOURCES rate_test.cpp LIBS buckrl_actor)
