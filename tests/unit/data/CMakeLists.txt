# unit tests: data
curb_add_gtest(NAME curb_unit_data SOURCES recording_test.cpp demonstrations_test.cpp stats_test.cpp
               LIBS curb::data LABELS unit)
