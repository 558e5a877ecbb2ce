# unit tests: planner (sampling planner, oracles, metrics)
curb_add_gtest(NAME curb_unit_planner
               SOURCES planner_test.cpp rule_based_oracle_test.cpp metrics_test.cpp
               LIBS curb::planner LABELS unit)
