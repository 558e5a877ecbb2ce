# The state of one road user (the ego or another object) in the scene's frame
# (Scene.header.frame_id) at the scene's time (Scene.header.stamp).

uint8 CLASS_UNKNOWN=0
uint8 CLASS_CAR=1
uint8 CLASS_TRUCK=2
uint8 CLASS_MOTORCYCLE=3

# Track id, unique within a scene.
int64 id

# Centre of the footprint along the frame's x axis, m.
float64 x_m

# Centre of the footprint along the frame's y axis, m.
float64 y_m

# Heading of the footprint, counter-clockwise from the frame's x axis, rad.
float64 yaw_rad

# Velocity of the footprint centre along the frame's x axis, m/s.
float64 vx_mps

# Velocity of the footprint centre along the frame's y axis, m/s.
float64 vy_mps

# Footprint length along the heading, m (> 0).
float64 length_m

# Footprint width across the heading, m (> 0).
float64 width_m

# Road-user class, one of CLASS_*.
uint8 object_class

# Predicted (or, for logged data, recorded) future poses of this object, t_s relative to the
# scene's stamp. May be empty: consumers then extrapolate at constant velocity.
TrajectoryPoint[] predicted_path
