# curb::client: the DDS client of curbd (Client, RemoteOracle). Links the generated types and the
# conversion layer (curb::msgs, idl/) privately: no DDS type appears in its public header.
curb_add_library(NAME client SOURCES src/client.cpp)
target_link_libraries(curb_client PUBLIC curb::core curb::planner PRIVATE curb::msgs fastrtps Threads::Threads)
