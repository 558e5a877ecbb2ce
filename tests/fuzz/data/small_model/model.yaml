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
vae: {in_channels: 7, rows: 32, cols: 128, patch: 4, channels: [8, 16], latent_dim: 8, score_centre_weight: 0, score_sigma_rows: 6, score_sigma_cols: 16}
classifier: {hidden: [8]}
dense: {in_channels: 4, rows: 32, cols: 128, channels: [8, 8], context_layers: 1, full_channels: 16, vs_bins_mps: [0, 2, 4, 6, 8, 10, 12, 14, 16, 18, 20, 22, 24], vd_bins_mps: [-2, -1, 0, 1, 2]}
distilled: {in_channels: 4, rows: 32, cols: 128, channels: [8, 8], context_layers: 1, full_channels: 16, vs_bins_mps: [0, 2, 4, 6, 8, 10, 12, 14, 16, 18, 20, 22, 24], vd_bins_mps: [-2, -1, 0, 1, 2], bilinear_position: true}
thresholds:
  ood_score: 0.050000000000000003
  ood_quantile: 0.94999999999999996
  free_logit: 0
  dense_free_logit: 0
  fallback_free_logit: 0
  dense_fallback_free_logit: 0
  distilled_free_logit: 0.5
  distilled_fallback_free_logit: -0.5
data_fingerprint: 0123456789abcdef
data_files:
  []
source_revision: test
created_utc: 2026-12-22T03:54:14Z
weight_checksums:
  dense.pt: cea160e007ef2bb3
  distilled.pt: fa3afc072880cf23
  g.pt: 90130c917bea994d
  vae.pt: 0c47642083165dbf
reports:
  {}
training_config: |
  seed: 1

