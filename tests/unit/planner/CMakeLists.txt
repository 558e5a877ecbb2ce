# unit tests: planner
