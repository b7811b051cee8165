add_subdirectory(sim)
add_subdirectory(control)
add_subdirectory(config)
add_subdirectory(eval)
