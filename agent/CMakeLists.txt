
add_subdirectory(mapping)
add_subdirectory(planning)
add_subdirectory(policies)
add_subdirectory(worker)
add_subdirectory(viz)
add_subdirectory(networks)
add_subdirectory(learned)
