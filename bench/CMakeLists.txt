add_subdirectory(pbm)
add_subdirectory(dem)
add_subdirectory(estimation)
