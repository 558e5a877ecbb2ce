# Unit tests of curbd's configuration and where an installed curbd finds its files (no DDS participant).
curb_add_gtest(NAME curb_unit_serving SOURCES curbd_config_test.cpp install_paths_test.cpp LIBS curb::serving LABELS unit)
