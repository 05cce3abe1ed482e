
add_subdirectory(policies)
