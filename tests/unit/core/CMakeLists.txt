curb_add_gtest(NAME curb_unit_core SOURCES status_test.cpp config_reader_test.cpp load_config_test.cpp hash_test.cpp
               geometry_test.cpp atomic_file_test.cpp
               LIBS curb::core LABELS unit)
