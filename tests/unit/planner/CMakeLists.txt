# unit tests: planner (sampling planner, oracles, metrics; one real-data test on a bundled window)
curb_add_gtest(NAME curb_unit_planner
               SOURCES planner_test.cpp rule_based_oracle_test.cpp metrics_test.cpp real_data_test.cpp
               LIBS curb::planner curb::data LABELS unit)
