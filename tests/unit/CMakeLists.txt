# Unit tests by module; none of them creates a DDS participant.
add_subdirectory(core)
add_subdirectory(road)
add_subdirectory(data)
add_subdirectory(grid)
add_subdirectory(planner)
add_subdirectory(learning)
add_subdirectory(msgs)
