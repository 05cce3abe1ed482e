
add_subdirectory(policies)
add_subdirectory(viz)
