curb_add_library(NAME core SOURCES src/status.cpp src/geometry.cpp src/config_reader.cpp src/load_config.cpp
                 src/hash.cpp src/atomic_file.cpp src/verdict.cpp)
target_link_libraries(curb_core PUBLIC Eigen3::Eigen PRIVATE yaml-cpp)
