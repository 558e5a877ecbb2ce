# The server side: grids, model, learning, DDS conversion, curbd and the curb CLI.
# Dependency rule: curbd links serving and dds (and through them grid and model), never learning.
add_subdirectory(grid)
add_subdirectory(model)
add_subdirectory(learning)
add_subdirectory(dds)
add_subdirectory(serving)
add_subdirectory(daemon)
add_subdirectory(cli)
