# curb::planner (see issue)
