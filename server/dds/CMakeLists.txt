# curb::dds: curbd's DDS side (scene -> drivable area pipeline, the two services, health) on top
# of the wire conventions and conversion layer of curb::msgs (idl/).
curb_add_server_library(NAME dds SOURCES src/admission.cpp src/log.cpp src/worker_pool.cpp src/compute_cost.cpp src/road_cache.cpp src/server.cpp)
target_link_libraries(curb_dds PUBLIC curb::msgs curb::planner curb::road curb::core fastrtps Threads::Threads)
