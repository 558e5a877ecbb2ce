# Unit tests of the interfaces and the conversion layer (no DDS participant).
curb_add_gtest(NAME curb_unit_msgs SOURCES convert_test.cpp msg2idl_test.cpp profile_test.cpp service_mapping_test.cpp
               LIBS curb::msgs LABELS unit)
add_dependencies(curb_unit_msgs curb_msg2idl)
# The preflight and the guarded decoder on real samples (real NGSIM scenes, the planner's
# candidates, the rule-based drivable area).
curb_add_gtest(NAME curb_unit_msgs_preflight SOURCES cdr_preflight_test.cpp
               LIBS curb::msgs curb_test_support curb::planner curb::road LABELS unit)
