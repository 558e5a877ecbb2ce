# The public SDK: domain types, road model, data ingestion, reference planner, DDS client.
# Each library lives in client/<name>/ with its own include root client/<name>/include/curb/<name>/,
# so a target sees only the headers of the libraries it links (see docs/architecture.md).
add_subdirectory(core)
add_subdirectory(road)
add_subdirectory(data)
add_subdirectory(planner)
add_subdirectory(client)
add_subdirectory(examples)
