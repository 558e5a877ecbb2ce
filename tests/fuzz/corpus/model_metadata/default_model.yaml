# Curb model directory metadata (see server/model/include/curb/model/model_metadata.hpp)
format_version: 3
grid: {rows: 32, cols: 128, resolution_m: 0.5}
channels: [others_occupancy, others_vs, others_vd, lane_markings, ego_occupancy, ego_vs, ego_vd]
normalisation:
  divider_value: 0.5
  max_extrapolation_s: 0.5
  road_edge_value: 1
  vd_scale_mps: 5
  vs_scale_mps: 30
horizon_s: 5
slice_dt_s: 0.5
vae: {in_channels: 7, rows: 32, cols: 128, patch: 4, channels: [32, 64, 64], latent_dim: 32, score_centre_weight: 50, score_sigma_rows: 4, score_sigma_cols: 12}
classifier: {hidden: [64]}
dense: {in_channels: 4, rows: 32, cols: 128, channels: [16, 32, 32], context_layers: 2, full_channels: 16, vs_bins_mps: [0, 2, 4, 6, 8, 10, 12, 14, 16, 18, 20, 22, 24], vd_bins_mps: [-2, -1, 0, 1, 2]}
distilled: {in_channels: 4, rows: 32, cols: 128, channels: [16, 32, 32], context_layers: 2, full_channels: 16, vs_bins_mps: [0, 2, 4, 6, 8, 10, 12, 14, 16, 18, 20, 22, 24], vd_bins_mps: [-2, -1, 0, 1, 2], bilinear_position: true}
thresholds:
  ood_score: 0.10092796415090576
  ood_quantile: 0.96999999999999997
  free_logit: -0.5
  dense_free_logit: 0.5
  fallback_free_logit: -1.25
  dense_fallback_free_logit: -2
  distilled_free_logit: 2
  distilled_fallback_free_logit: -0.5
data_fingerprint: 6bdb3642173c614b
data_files:
  - {name: us101_crwin_02.csv, hash: 7b254ca079c4090a, size_bytes: 250245}
  - {name: us101_crwin_03.csv, hash: eb466bed8202ce29, size_bytes: 177247}
  - {name: us101_crwin_04.csv, hash: 8a09add3ab0a0533, size_bytes: 111860}
  - {name: us101_crwin_06.csv, hash: ee32a78c8e566195, size_bytes: 157100}
  - {name: us101_crwin_08.csv, hash: 6c25b985d58af943, size_bytes: 124064}
  - {name: us101_crwin_09.csv, hash: 399037e5e12f4e97, size_bytes: 147818}
  - {name: us101_crwin_11.csv, hash: 5df903abb5abe864, size_bytes: 139048}
  - {name: us101_crwin_12.csv, hash: 657a5078c003b840, size_bytes: 172475}
  - {name: us101_crwin_14.csv, hash: 5fae50cbfe681dd4, size_bytes: 139195}
  - {name: us101_crwin_15.csv, hash: 3e98f58488ec5dfb, size_bytes: 202531}
  - {name: us101_crwin_16.csv, hash: 7ccb0d7f3ad4211e, size_bytes: 136483}
  - {name: us101_crwin_17.csv, hash: 9363500bcae54cf1, size_bytes: 223974}
  - {name: us101_crwin_18.csv, hash: 368869cec602d888, size_bytes: 254507}
  - {name: us101_crwin_23.csv, hash: e53f463f98913095, size_bytes: 473872}
  - {name: us101_crwin_24.csv, hash: 0236fc4cf60dc043, size_bytes: 373732}
  - {name: us101_crwin_25.csv, hash: 41c0920eaffec749, size_bytes: 175070}
  - {name: us101_crwin_26.csv, hash: 61963abe6eca384b, size_bytes: 136955}
  - {name: us101_crwin_28.csv, hash: 095bfd6ce52ac5c4, size_bytes: 156652}
source_revision: cf30c58eb41c70bfbf38925d38bde52d15ece73e
created_utc: 2026-12-17T21:37:43Z
weight_checksums:
  dense.pt: 2542d159cc309085
  distilled.pt: 155b135a14c470f6
  g.pt: 809be52ab9be8a1c
  vae.pt: 7236b0f056cc94c6
reports:
  alg1_constrained_labels: 6397
  alg1_converged: 0
  alg1_iterations: 6
  alg1_last_collision_pct: 0
  alg1_last_no_solution_pct: 2
  alg1_last_offroad_pct: 3.2000000000000002
  alg1_planner_free_labels: 0
  dense_agreement_pairs: 18168
  dense_agreement_pct: 74.653236459709376
  dense_calibration_collision_pct: 0.16666666666666666
  dense_calibration_demos: 600
  dense_calibration_no_solution_pct: 5.5
  dense_calibration_offroad_pct: 1.1666666666666667
  dense_check_ms_median: 8.90883
  dense_check_ms_p99: 12.865708409999989
  dense_drivable_area_ms_median: 9.1416915000000003
  dense_drivable_area_ms_p99: 15.778861269999993
  dense_fallback_calibration_collision_pct: 0.5
  dense_fallback_calibration_demos: 600
  dense_fallback_calibration_no_solution_pct: 0
  dense_fallback_calibration_offroad_pct: 1
  dense_fallback_free_logit_threshold: -2
  dense_free_logit_threshold: 0.5
  dense_validation_expert_free_pct: 93.88333333333334
  dense_validation_expert_free_pct_at_0: 93.88333333333334
  distill_seconds: 808.55941589500003
  distilled_agreement_pct: 94.710719121834174
  distilled_agreement_poses: 194223
  distilled_calibration_collision_pct: 0.16666666666666666
  distilled_calibration_demos: 600
  distilled_calibration_no_solution_pct: 5.166666666666667
  distilled_calibration_offroad_pct: 0
  distilled_fallback_calibration_collision_pct: 0
  distilled_fallback_calibration_demos: 600
  distilled_fallback_calibration_no_solution_pct: 0
  distilled_fallback_calibration_offroad_pct: 0
  distilled_fallback_free_logit_threshold: -0.5
  distilled_free_logit_threshold: 2
  distilled_mean_abs_logit_error: 1.1469619862540441
  distilled_teacher_poses: 1638761
  figure2_expert_above_p_th_pct: 3.7000000000000002
  figure2_expert_score_median: 0.062213925644755363
  figure2_samples: 2000
  figure2_too_close_above_expert_q95_pct: 95.25
  figure2_too_close_above_p_th_pct: 89.25
  figure2_too_close_score_median: 0.11780785024166107
  g_calibration_collision_pct: 0.16666666666666666
  g_calibration_demos: 600
  g_calibration_no_solution_pct: 0.66666666666666663
  g_calibration_offroad_pct: 0.83333333333333337
  g_fallback_calibration_collision_pct: 0.16666666666666666
  g_fallback_calibration_demos: 600
  g_fallback_calibration_no_solution_pct: 0
  g_fallback_calibration_offroad_pct: 0
  g_fallback_free_logit_threshold: -1.25
  g_free_logit_threshold: -0.5
  g_pairs_per_s: 17943.199976373424
  g_validation_expert_free_pct: 97.233333333333334
  g_validation_expert_free_pct_at_0: 97.233333333333334
  ood_threshold: 0.10092796415090576
  train_demos: 1817
  train_wall_s_this_run: 526.12141256699999
  vae_validation_rmse: 0.07770730322226882
  validation_demos: 1073
  validation_expert_score_median: 0.062328703701496124
training_config: |
  # `curb train` configuration (server/learning/include/curb/learning/train_config.hpp).
  # Shipped model: curb train --config config/train.yaml --data <training windows> --out models/default
  seed: 7
  torch_threads: 1        # intra-op threads of libtorch; oneDNN/OpenBLAS do the heavy lifting
  checkpoints: true       # OUT/checkpoint/ after every epoch / iteration; a rerun resumes

  data:
    frame_stride: 5             # every 0.5 s of the 10 Hz log starts a demonstration
    validation_fraction: 0.2    # share of the windows (SplitWindows, seeded) used for validation
    neighbour_radius_m: 60.0

  grid: {}                      # the paper's grid: 7 x 32 x 128, 0.5 m, 11 slices of 0.5 s

  planner:                      # the paper's planner (same values as config/planner.yaml)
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
    arch: {in_channels: 7, rows: 32, cols: 128, patch: 4, channels: [32, 64, 64], latent_dim: 32,
           # beyond the paper: the reconstruction error is weighted towards the ego's surroundings
           # (weight 1 + 50 * Gaussian of 2 m x 6 m around the grid centre), see docs/learning.md
           score_centre_weight: 50.0, score_sigma_rows: 4.0, score_sigma_cols: 12.0}
    epochs: 4
    batch_size: 64
    learning_rate: 0.001
    beta_cycles: 3              # Fu et al. 2019: M cycles over all steps
    beta_ramp_proportion: 0.5   # R: beta rises linearly over this share of each cycle, then stays
    beta_max: 1.0
    kl_normaliser: 28672.0      # KL / (7*32*128): per-element ELBO weighting
    ood_quantile: 0.97          # p_th = this quantile of the validation experts' reconstruction RMSE

  figure2:
    gap_m: 1.0                  # the nearest other moved to 1 m in front of the ego's bumper
    reference_quantile: 0.95
    max_samples: 2000

  constraint:
    classifier: {hidden: [64]}
    max_iterations: 6
    min_iterations: 3
    demos_per_iteration: 250    # seeded random subset of the training demonstrations per iteration
    steps_per_iteration: 150
    batch_size: 64              # half expert (free), half constrained
    learning_rate: 0.0005
    reconstruction_weight: 1.0
    kl_weight: 1.0
    rate_tolerance_pct: 0.5
    label_tolerance: 0.2
    obvious_per_demo: 2         # beyond the paper: ego on another vehicle / off the road
    # beyond the paper: one more per demonstration at the boundary of a collision, the ego's
    # footprint overlapping a logged other's by 0.25-1.5 m behind, in front or beside it (the
    # obvious pairs above are deep overlaps only); session 9, docs/learning.md
    obvious_contact_per_demo: 1
    contact_min_overlap_m: 0.25
    contact_max_overlap_m: 1.5
    label_metric_violations: true  # beyond the paper: planner pairs that collide / leave the road -> constrained
    expert_free_quantile: 0.0      # 0: free-logit threshold 0 (0.003 was tried: threshold -5.1, 6.6% collisions on the validation windows)
    # beyond the paper: in a scene the density model finds rare as a whole (the expert pair scores
    # above p_th), a planner pair is constrained only when its score is (1 + margin) x the
    # expert's own; session 3: held-out no-solution 8.2 -> 3.0 % (valid starts), docs/learning.md
    expert_relative_margin: 0.5
    # beyond the paper: the planner pairs only the margin kept from g's constrained label (above
    # p_th) are constrained for the dense model, which keeps the paper's labels (docs/learning.md)
    dense_learns_rare_scene_pairs: true
    # beyond the paper: g's and the dense model's thresholds from the planner's own rates on
    # 600 validation demonstrations: the smallest off-road + no-solution rate among the
    # thresholds -4, -3.75, ..., 2 whose collision rate is at most half the paper's 0.5 %
    # (safety first; validation windows are easier than the held-out ones); docs/learning.md
    planner_calibration_demos: 600
    planner_calibration_max_collision_pct: 0.25
    planner_calibration_min_logit: -4.0
    planner_calibration_max_logit: 2.0
    planner_calibration_step: 0.25
    # beyond the paper: the fallback threshold of the relaxed check (the planner's
    # relaxed_fallback asks it when the strict one leaves no candidate): on 600 consistent
    # validation demonstrations, the smallest off-road + no-solution rate among the fallback
    # thresholds -4, -3.75, ... up to the strict one that add at most 0.25 collision points
    planner_calibration_fallback: true
    planner_calibration_fallback_max_added_collision_pct: 0.25

  dense:
    # Input: the 4 state channels of each mask slice; output: one free-logit map per ego velocity
    # bin (vs x vd), bilinear between bins, clamped at the ends (docs/learning.md)
    arch: {in_channels: 4, rows: 32, cols: 128, channels: [16, 32, 32], context_layers: 2, full_channels: 16,
           vs_bins_mps: [0, 2, 4, 6, 8, 10, 12, 14, 16, 18, 20, 22, 24], vd_bins_mps: [-2, -1, 0, 1, 2]}
    epochs: 2
    batch_size: 64
    learning_rate: 0.001
    expert_free_quantile: 0.0

