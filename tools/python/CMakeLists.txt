# `import buckrl`: the pybind11 module, built into build/python/ (./buckrl.sh python SCRIPT
# puts it on PYTHONPATH). Debian's python3-numpy belongs to /usr/bin/python3, so that is the
# interpreter the module is built for; without pybind11 (the docker image) it is skipped.
if(EXISTS /usr/bin/python3 AND NOT DEFINED Python_EXECUTABLE)
  set(Python_EXECUTABLE /usr/bin/python3)
endif()
set(PYBIND11_FINDPYTHON ON)
find_package(pybind11 CONFIG QUIET)
if(NOT pybind11_FOUND)
  message(STATUS "pybind11 not found: the Python module is not built (./buckrl.sh deps python installs it)")
  return()
endif()
pybind11_add_module(buckrl_python module.cpp vector_env.cpp)
set_target_properties(buckrl_python PROPERTIES OUTPUT_NAME buckrl
                      LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python)
target_link_libraries(buckrl_python PRIVATE buckrl_controllers buckrl_eval buckrl_rl
                      nlohmann_json::nlohmann_json fmt::fmt)
