# curb::data: NGSIM and CommonRoad readers, demonstrations, scene statistics.
curb_add_library(NAME data SOURCES src/recording.cpp src/ngsim_reader.cpp src/commonroad_reader.cpp src/demonstrations.cpp src/stats.cpp)
target_link_libraries(curb_data PUBLIC curb::road PRIVATE tinyxml2::tinyxml2)
