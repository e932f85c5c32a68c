add_subdirectory(lib)
add_subdirectory(bag)
add_subdirectory(sim)
add_subdirectory(tools)
