add_subdirectory(pbm)
add_subdirectory(dem)
