# Unit tests of curbd's configuration (no DDS participant).
curb_add_gtest(NAME curb_unit_serving SOURCES curbd_config_test.cpp LIBS curb::serving LABELS unit)
