# unit tests: grid (encoder geometry and channels, pictures, real-data smoke test)
curb_add_gtest(NAME curb_unit_grid
               SOURCES grid_encoder_test.cpp grid_image_test.cpp grid_real_data_test.cpp
               LIBS curb::grid curb::data opencv_imgcodecs LABELS unit)
