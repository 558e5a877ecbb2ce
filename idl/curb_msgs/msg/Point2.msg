# A planar point in the frame of the enclosing message's header (header.frame_id).

# Position along the frame's x axis, m.
float64 x_m

# Position along the frame's y axis (left of x, REP 103), m.
float64 y_m
