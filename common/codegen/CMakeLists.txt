# Exported controllers: C99 generated from a checkpoint, that C compiled and loaded back, and
# cross-compiled into a Cortex-M4F image run in QEMU (processor in the loop).
set(fw_dir ${CMAKE_CURRENT_SOURCE_DIR}/firmware)
set(fw_files ${fw_dir}/startup_m4.c ${fw_dir}/pil_main.c ${fw_dir}/pil_link.h
             ${fw_dir}/mps2_an386.ld)
file(READ ${fw_dir}/startup_m4.c FW_STARTUP)
file(READ ${fw_dir}/pil_main.c FW_MAIN)
file(READ ${fw_dir}/pil_link.h FW_LINK_H)
file(READ ${fw_dir}/mps2_an386.ld FW_LD)
configure_file(firmware_sources.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/firmware_sources.cpp @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${fw_files})

add_library(buckrl_codegen c_template.cpp c_export.cpp c_controller.cpp verify.cpp firmware.cpp
                           pil_controller.cpp ${CMAKE_CURRENT_BINARY_DIR}/firmware_sources.cpp)
target_include_directories(buckrl_codegen PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(buckrl_codegen PUBLIC buckrl_train buckrl_eval fmt::fmt PRIVATE ${CMAKE_DL_LIBS})

buckrl_test(codegen_test SOURCES c_export_test.cpp LIBS buckrl_codegen LABELS integration)
buckrl_test(pil_test SOURCES pil_controller_test.cpp firmware_test.cpp LIBS buckrl_codegen
            LABELS pil TIMEOUT 300)
