vae: {in_channels: 7, rows: 32, cols: 128, patch: 4, channels: [8, 16], latent_dim: 8, score_centre_weight: 0, score_sigma_rows: 6, score_sigma_cols: 16}
classifier: {hidden: [8]}
dense: {in_channels: 4, rows: 32, cols: 128, channels: [8, 8], context_layers: 1, full_channels: 16, vs_bins_mps: [0, 2, 4, 6, 8, 10, 12, 14, 16, 18, 20, 22, 24], vd_bins_mps: [-2, -1, 0, 1, 2]}
