add_subdirectory(tetcast)
