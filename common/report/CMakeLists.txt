# `buckrl report`: the paper's evaluation as one HTML page, trained and measured here.
add_library(buckrl_report paper_report.cpp)
target_include_directories(buckrl_report PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(buckrl_report PUBLIC buckrl_controllers buckrl_train buckrl_eval fmt::fmt)

buckrl_test(report_test SOURCES paper_report_test.cpp LIBS buckrl_report LABELS integration TIMEOUT 900)
