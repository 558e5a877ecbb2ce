# A few steps of every phase of `curb train`: proves the pipeline in CI (not a useful model).
seed: 7
torch_threads: 1
checkpoints: true
data: {frame_stride: 20, validation_fraction: 0.5, neighbour_radius_m: 60.0}
grid: {}
planner:
  horizon_s: 5.0
  trajectory_dt_s: 0.1
  slice_dt_s: 0.5
  num_lateral_targets: 7
  num_speed_targets: 13
  min_target_speed_mps: 0.0
  max_target_speed_mps: 24.0
  lateral_jerk_weight: 1.0
  longitudinal_jerk_weight: 1.0
  speed_weight: 1.0
  lane_offset_weight: 1.0
  fallback_lane_width_m: 3.7
  low_speed_threshold_mps: 5.0     # lateral motion with distance, not time, below (0: off)
  low_speed_min_path_m: 10.0        # along a lateral path at least this long
  low_speed_max_heading_rad: 0.3   # largest heading against the road from that motion
  relaxed_fallback: true           # no candidate allowed: ask again with the model's fallback threshold
  metrics: {max_extrapolation_s: 0.5}
vae:
  arch: {in_channels: 7, rows: 32, cols: 128, patch: 4, channels: [16, 32], latent_dim: 8}
  epochs: 1
  batch_size: 32
  learning_rate: 0.001
  beta_cycles: 1
  beta_ramp_proportion: 0.5
  beta_max: 1.0
  kl_normaliser: 28672.0
  ood_quantile: 0.95
figure2: {gap_m: 1.0, reference_quantile: 0.95, max_samples: 50}
constraint:
  classifier: {hidden: [16]}
  max_iterations: 2
  min_iterations: 1
  demos_per_iteration: 8
  steps_per_iteration: 3
  batch_size: 16
  learning_rate: 0.0005
  reconstruction_weight: 1.0
  kl_weight: 1.0
  rate_tolerance_pct: 0.5
  label_tolerance: 0.2
  obvious_per_demo: 1
  obvious_contact_per_demo: 1
  contact_min_overlap_m: 0.25
  contact_max_overlap_m: 1.5
  planner_free_share: 0.3
  planner_calibration_demos: 16
  planner_calibration_fallback: true
dense:
  arch: {in_channels: 4, rows: 32, cols: 128, channels: [8, 16], context_layers: 1, full_channels: 8,
         vs_bins_mps: [0, 8, 16, 24], vd_bins_mps: [-1, 0, 1]}
  epochs: 1
  batch_size: 32
  learning_rate: 0.001
