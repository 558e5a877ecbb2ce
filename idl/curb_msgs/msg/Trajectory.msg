# A trajectory: timed poses with strictly increasing t_s, in the scene's frame.

# The poses, ordered by t_s.
TrajectoryPoint[] points
