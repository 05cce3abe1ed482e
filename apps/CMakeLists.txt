add_subdirectory(ans)
