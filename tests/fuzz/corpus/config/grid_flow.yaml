{rows: 16, cols: 64, resolution_m: 1.0}
