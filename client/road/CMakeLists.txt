# curb::road: reference path (Frenet frame), road model, Frenet view of scenes.
curb_add_library(NAME road SOURCES src/frenet.cpp src/road_model.cpp src/frenet_scene.cpp)
target_link_libraries(curb_road PUBLIC curb::core)
