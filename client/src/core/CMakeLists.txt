curb_add_library(NAME core SOURCES status.cpp geometry.cpp config_reader.cpp atomic_file.cpp)
target_link_libraries(curb_core PUBLIC Eigen3::Eigen PRIVATE yaml-cpp)
