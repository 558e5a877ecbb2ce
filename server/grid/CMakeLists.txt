# curb::grid: the paper's ego-centric dynamic occupancy grids (7 x 32 x 128 float32 CHW) and
# pictures of them. Used by learning (training data), model (inference) and the curb tool.
curb_add_server_library(NAME grid SOURCES src/grid_encoder.cpp src/grid_image.cpp)
target_link_libraries(curb_grid
  PUBLIC curb::core curb::road curb::data opencv_core opencv_imgproc
  PRIVATE opencv_imgcodecs)
