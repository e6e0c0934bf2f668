add_subdirectory(dem)
add_subdirectory(fluid)
