# curb::planner: the reference sampling planner, the unconstrained and rule-based oracles, metrics.
curb_add_library(NAME planner SOURCES src/constraint_oracle.cpp src/polynomial.cpp src/frenet_planner.cpp
                 src/unconstrained_oracle.cpp src/rule_based_oracle.cpp src/metrics.cpp)
target_link_libraries(curb_planner PUBLIC curb::road curb::core)
