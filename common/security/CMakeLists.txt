# DDS Security keystores: made with openssl (`buckrl security init`), checked per role.
add_library(buckrl_security security.cpp)
target_include_directories(buckrl_security PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(buckrl_security PUBLIC buckrl_transport buckrl_config_core fmt::fmt)
