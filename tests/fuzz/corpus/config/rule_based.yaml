# Rule-based constraint oracle: a hand-written baseline for the learned constraints.
# Every key is required; units are in the key suffixes (SI).

# Required bumper-to-bumper gap to the vehicle ahead (centre ahead along s, lateral
# extents overlapping): standstill_distance_m + time_gap_s * ego speed along the road.
time_gap_s: 1.0
standstill_distance_m: 2.0
# The time gap is enforced from this time of the plan on: a plan must have opened the gap
# by then. US-101 drivers follow closer than 1 s in about half of the demonstrations; with
# the gap enforced from 1 s on, 18-44 % of the scenes of dense windows (02, 13, 23, 27) had
# no allowed candidate, from 3 s on 1-9 % (measured with the bundled windows).
time_gap_enforced_from_s: 3.0

# Extra clearance between the ego footprint and the road edges.
road_edge_margin_m: 0.0
# Others' footprints are inflated by this on every side for the collision check.
collision_margin_m: 0.0

# Others whose future ends more than this before a checked time are left out then.
max_extrapolation_s: 0.5
