# The drivable area Curb infers for a scene: one ego-centric grid per time step of the horizon.
# Published by curbd on rt/curb/drivable_area for every scene received on rt/curb/scene, and
# returned by the get_drivable_area service.

# stamp and frame_id of the scene this area was computed for.
std_msgs/Header header

# Number of rows (cells across the road) of every slice.
uint32 rows

# Number of columns (cells along the road) of every slice.
uint32 cols

# Edge length of a cell, m.
float64 resolution_m

# The slices, ordered by t_s.
MaskSlice[] slices

# Out-of-distribution score of the scene (the density model's reconstruction error; larger is
# less like the training data; 0 for backends without a density model).
float64 ood_score

# True when ood_score exceeds the model's threshold: the constraints extrapolate.
bool out_of_distribution
