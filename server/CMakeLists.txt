# The server side: grids, model, learning, DDS conversion, curbd and the curb CLI.
# Dependency rule: curbd links grid, model and dds, never learning.
add_subdirectory(grid)
add_subdirectory(model)
add_subdirectory(learning)
add_subdirectory(dds)
add_subdirectory(daemon)
add_subdirectory(cli)
