# Rule-based constraint oracle: a hand-written baseline for the learned constraints.
# Every key is required; units are in the key suffixes (SI).

# Required bumper-to-bumper gap to the vehicle ahead (centre ahead along s, lateral
# extents overlapping): standstill_distance_m + time_gap_s * ego speed along the road.
time_gap_s: 1.0
standstill_distance_m: 2.0
# The time gap is enforced from this time of the plan on, so that a start state that
# already follows closely (frequent in dense NGSIM traffic) can be planned out of.
time_gap_enforced_from_s: 1.0

# Extra clearance between the ego footprint and the road edges.
road_edge_margin_m: 0.0
# Others' footprints are inflated by this on every side for the collision check.
collision_margin_m: 0.0

# Others whose future ends more than this before a checked time are left out then.
max_extrapolation_s: 0.5
