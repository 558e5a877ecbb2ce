# Examples of planners integrated with Curb.
# remote_planner: the reference FrenetPlanner against curbd through curb::client::RemoteOracle.
add_executable(curb_example_remote_planner remote_planner.cpp)
target_link_libraries(curb_example_remote_planner PRIVATE curb::client curb::planner curb::data curb_warnings)
# standalone/ is a separate CMake project built against an installed Curb (see its CMakeLists.txt;
# tests/integration/install_test.sh installs to a temporary prefix and builds it).
