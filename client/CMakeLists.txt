# The public SDK: domain types, road model, data ingestion, reference planner, DDS client.
add_subdirectory(src/core)
add_subdirectory(src/road)
add_subdirectory(src/data)
add_subdirectory(src/planner)
add_subdirectory(src/client)
add_subdirectory(examples)
