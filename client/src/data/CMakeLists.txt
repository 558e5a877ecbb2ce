# curb::data: NGSIM and CommonRoad readers, demonstrations, scene statistics.
curb_add_library(NAME data SOURCES recording.cpp ngsim_reader.cpp commonroad_reader.cpp demonstrations.cpp stats.cpp)
target_link_libraries(curb_data PUBLIC curb::road PRIVATE tinyxml2::tinyxml2)
