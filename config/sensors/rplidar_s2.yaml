# Slamtec RPLiDAR S2 navigation LiDAR (datasheet): 10 Hz scan, 32 kHz sample
# rate -> 3200 samples per revolution, range 0.05-30 m, +/-30 mm accuracy.
scan_rate: 10.0            # [Hz]
samples_per_revolution: 3200
min_range: 0.05            # [m]
max_range: 30.0            # [m]
range_noise_sigma: 0.02    # [m]
dropout_probability: 0.0   # lost returns (the SLAM benchmark uses 0.02: SimConfig::nav_dropout)
