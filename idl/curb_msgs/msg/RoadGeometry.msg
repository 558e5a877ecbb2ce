# The road around the ego, in the scene's frame.

# Reference line in the direction of travel (at least 2 distinct points); defines the Frenet
# frame: s along it, d lateral with left positive, m.
Point2[] reference_line

# Lane dividers (solid or dashed).
LaneMarking[] markings

# Leftmost drivable boundary, m.
Point2[] left_edge

# Rightmost drivable boundary, m.
Point2[] right_edge

# Speed limit, m/s (> 0).
float64 speed_limit_mps
