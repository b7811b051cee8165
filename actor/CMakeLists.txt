add_library(buckrl_actor actor.cpp)
target_include_directories(buckrl_actor PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(buckrl_actor PUBLIC buckrl_service)

add_executable(buckrl-actor main.cpp)
target_link_libraries(buckrl-actor PRIVATE buckrl_actor CLI11::CLI11)
