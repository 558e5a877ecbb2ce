# A timed planar pose, in the frame of the enclosing message's header (header.frame_id).

# Time relative to the scene's header.stamp, s (>= 0 for planned and predicted poses).
float64 t_s

# Position of the footprint centre along the frame's x axis, m.
float64 x_m

# Position of the footprint centre along the frame's y axis, m.
float64 y_m

# Heading, counter-clockwise from the frame's x axis, rad.
float64 yaw_rad

# Speed along the heading, m/s.
float64 speed_mps
