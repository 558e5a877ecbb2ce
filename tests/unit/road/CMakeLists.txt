# unit tests: road
curb_add_gtest(NAME curb_unit_road SOURCES frenet_test.cpp road_model_test.cpp frenet_scene_test.cpp
               LIBS curb::road LABELS unit)
