# Unit tests of the interfaces and the conversion layer (no DDS participant).
curb_add_gtest(NAME curb_unit_msgs SOURCES convert_test.cpp diagnostics_test.cpp msg2idl_test.cpp profile_test.cpp
               occupancy_grid_test.cpp ros_graph_test.cpp service_mapping_test.cpp
               LIBS curb::msgs LABELS unit)
add_dependencies(curb_unit_msgs curb_msg2idl)
# The preflight, the guarded decoder and the rmw_cyclonedds request header on real samples (real
# NGSIM scenes, the planner's candidates, the rule-based drivable area and verdicts).
curb_add_gtest(NAME curb_unit_msgs_preflight SOURCES cdr_preflight_test.cpp request_header_test.cpp
               LIBS curb::msgs curb_test_support curb::planner curb::road LABELS unit)
# ROS 2 parity of the generated IDL: Debian's rosidl (python3-rosidl, run with /usr/bin/python3,
# not a pyenv python3) reads each .msg/.srv as a ROS 2 build does and each IDL file curb_msg2idl
# generated from it (CURB_MSGS_IDL_DIR); fields, types, constants and defaults must agree (see
# rosidl_parity_test.py). The IDL is built by `all` (curb::msgs -> curb_msgs_types ->
# curb_msgs_idl); the test fails, naming the file, when it is missing.
set(curb_upstream_ros_packages)
foreach(pkg builtin_interfaces diagnostic_msgs geometry_msgs nav_msgs std_msgs)
  list(APPEND curb_upstream_ros_packages ${PROJECT_SOURCE_DIR}/idl/ros/${pkg})
endforeach()
add_test(NAME RosidlParity.curb_msgs
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/rosidl_parity_test.py
                 ${CURB_MSGS_IDL_DIR} ${PROJECT_SOURCE_DIR}/idl/curb_msgs
         WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
add_test(NAME RosidlParity.upstream_ros_types
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/rosidl_parity_test.py
                 ${CURB_MSGS_IDL_DIR} ${curb_upstream_ros_packages}
         WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(RosidlParity.curb_msgs RosidlParity.upstream_ros_types PROPERTIES LABELS unit)
