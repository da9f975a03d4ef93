# Velodyne VLP-32C timing and geometry. The default firing timing is the one
# of the velodyne_pointcloud driver (VLP-32C: one firing cycle = 55.296 us,
# lasers fire in pairs 2.304 us apart, 16 pairs per cycle). The thesis' model
# (46.08 us cycle, 1.152 us per laser) is selectable with timing: thesis.
# Vertical angles: VLP-32C user manual, laser ID order 0..31 (the order the
# lasers fire in); ring = index into the sorted (bottom-up) angle list.
model: VLP-32C
rpm: 600                       # [rev/min] 300..1200
max_range: 200.0               # [m]
min_range: 0.5                 # [m]
range_noise_sigma: 0.015       # [m] (datasheet: +/-3 cm accuracy, typical)
dropout_probability: 0.0       # lost returns (the SLAM benchmark uses 0.01: SimConfig::vlp_dropout)
timing: velodyne               # velodyne | thesis
timing_models:
  velodyne: {cycle_us: 55.296, group_us: 2.304, lasers_per_group: 2}
  thesis:   {cycle_us: 46.08,  group_us: 1.152, lasers_per_group: 1}
vertical_angles_deg: [-25.0, -1.0, -1.667, -15.639, -11.31, 0.0, -0.667, -8.843,
                      -7.254, 0.333, -0.333, -6.148, -5.333, 1.333, 0.667, -4.0,
                      -4.667, 1.667, 1.0, -3.667, -3.333, 3.333, 2.333, -2.667,
                      -3.0, 7.0, 4.667, -2.333, -2.0, 15.0, 10.333, -1.333]
# Azimuth offsets per laser (VLP-32C manual, deg), order as above.
azimuth_offsets_deg: [1.4, -4.2, 1.4, -1.4, 1.4, -1.4, 4.2, -1.4,
                      1.4, -4.2, 1.4, -1.4, 4.2, -1.4, 4.2, -1.4,
                      1.4, -4.2, 1.4, -4.2, 4.2, -1.4, 1.4, -1.4,
                      1.4, -1.4, 1.4, -4.2, 4.2, -1.4, 1.4, -1.4]
