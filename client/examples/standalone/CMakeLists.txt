# A planner project outside the Curb tree that uses an installed Curb:
#   cmake --install build --prefix /opt/curb
#   cmake -S client/examples/standalone -B /tmp/planner -DCMAKE_PREFIX_PATH=/opt/curb
#   cmake --build /tmp/planner && /tmp/planner/planner --domain 0 --profile /opt/curb/share/curb/config/fastdds_loopback.xml
cmake_minimum_required(VERSION 3.20)
project(curb_standalone_planner LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(curb REQUIRED)

add_executable(planner planner.cpp)
target_link_libraries(planner PRIVATE curb::client)
