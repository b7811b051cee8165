# Exported controllers: C99 generated from a checkpoint, and that C compiled and loaded back.
add_library(buckrl_codegen c_template.cpp c_export.cpp c_controller.cpp verify.cpp)
target_include_directories(buckrl_codegen PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(buckrl_codegen PUBLIC buckrl_train buckrl_eval fmt::fmt PRIVATE ${CMAKE_DL_LIBS})

buckrl_test(codegen_test SOURCES c_export_test.cpp LIBS buckrl_codegen LABELS integration)
