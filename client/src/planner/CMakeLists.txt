# curb::planner: the reference sampling planner, the unconstrained and rule-based oracles, metrics.
curb_add_library(NAME planner SOURCES constraint_oracle.cpp polynomial.cpp frenet_planner.cpp
                 unconstrained_oracle.cpp rule_based_oracle.cpp metrics.cpp)
target_link_libraries(curb_planner PUBLIC curb::road curb::core)
