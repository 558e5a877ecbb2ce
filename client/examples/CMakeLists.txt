# Examples of planners integrated with Curb.
