add_library(buckrl_transport dds.cpp topics.cpp discovery.cpp log_limiter.cpp)
target_include_directories(buckrl_transport PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(buckrl_transport PUBLIC buckrl_idl buckrl_util CycloneDDS::ddsc fmt::fmt)

buckrl_test(transport_test SOURCES dds_test.cpp discovery_test.cpp log_limiter_test.cpp LIBS buckrl_transport)
