vae: {in_channels: 7, rows: 32, cols: 128, patch: 4, channels: [32, 64, 64], latent_dim: 32, score_centre_weight: 50, score_sigma_rows: 4, score_sigma_cols: 12}
classifier: {hidden: [64]}
dense: {in_channels: 4, rows: 32, cols: 128, channels: [16, 32, 32], context_layers: 2, full_channels: 16, vs_bins_mps: [0, 2, 4, 6, 8, 10, 12, 14, 16, 18, 20, 22, 24], vd_bins_mps: [-2, -1, 0, 1, 2]}
