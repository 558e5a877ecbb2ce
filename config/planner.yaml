# Reference sampling planner (the paper, Sec. IV "Motion Plan for Optimization").
# 91 candidates = 7 lateral targets x 13 target speeds over a 5 s horizon in the Frenet frame.
# Every key is required except check_batch_candidates (0 when absent); units are in the key
# suffixes (SI).

horizon_s: 5.0                # T: duration of every candidate
trajectory_dt_s: 0.1          # time between points of a candidate trajectory (51 points)
slice_dt_s: 0.5               # time between grid slices t_k (11 slices, ego_at_slices)
num_lateral_targets: 7        # evenly from the left lane centre to the right lane centre
num_speed_targets: 13         # evenly from min to max target speed
min_target_speed_mps: 0.0
max_target_speed_mps: 24.0

# Cost = lateral_jerk_weight * int d'''^2 dt + longitudinal_jerk_weight * int s'''^2 dt
#      + speed_weight * (v(T) - speed limit)^2 + lane_offset_weight * (d(T) - ego lane centre)^2
lateral_jerk_weight: 1.0
longitudinal_jerk_weight: 1.0
speed_weight: 1.0
lane_offset_weight: 1.0

# Lane width for the outer lateral targets when the road shows a single lane and no edges.
fallback_lane_width_m: 3.7
# Low-speed mode (Werling et al. 2010): a candidate slower than low_speed_threshold_mps at
# its start or end moves laterally with the distance it travels, not with time (0: off, the
# paper's d(t) for all), along a lateral path at least low_speed_min_path_m long whose
# heading against the road stays within low_speed_max_heading_rad. A standing ego keeps its
# heading instead of sliding or turning on the spot.
low_speed_threshold_mps: 5.0
low_speed_min_path_m: 10.0
low_speed_max_heading_rad: 0.3
# When the oracle allows no candidate, ask it again with its relaxed constraint (a learned
# model's fallback free-logit threshold; rule-based and unconstrained have none) and take the
# cheapest candidate it allows then. false: the paper's planner, one strict check.
relaxed_fallback: true
# 0: one check of all 91 candidates. N >= 1: check them in order of cost, N at a time, and stop
# after the first batch that allows one (the same choice, fewer poses checked; optional key).
check_batch_candidates: 0

metrics:
  # Others whose logged future ends more than this before a planned time are left out then.
  max_extrapolation_s: 0.5
