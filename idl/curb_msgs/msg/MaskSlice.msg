# One time slice of a drivable-area mask: an ego-centric grid whose columns run along the road
# tangent (origin_yaw_rad) and whose rows run across it. The centre of cell (row r, col c) lies
# (c + 0.5 - cols/2) * resolution_m ahead of and (rows/2 - r - 0.5) * resolution_m to the left of
# the grid centre (origin); row 0 is the leftmost row, col 0 the rearmost column.

# Time of the slice relative to the scene's stamp, s (slice k at k * 0.5 s).
float64 t_s

# Grid centre along the scene frame's x axis, m.
float64 origin_x_m

# Grid centre along the scene frame's y axis, m.
float64 origin_y_m

# Direction of the grid's columns (the road tangent), counter-clockwise from x, rad.
float64 origin_yaw_rad

# Probability that the ego may occupy each cell centre at t_s, 0..255 (255 = free),
# row-major, rows * cols values.
uint8[] free_probability
