# Issue 12 study (b), grade 3 of 4 (mocap_imu = good, typical, degraded, poor): a motion capture at
# the edge of its volume (few cameras, partial occlusion) and an older consumer MEMS gyro. Densities N
# per sqrt(Hz) (per-sample sigma N sqrt(f), f = 100 Hz payload and cables, 500 Hz quadrotors;
# docs/MODEL.md §19.2); bias random walks per sqrt(s). White noise only: no vibration, no outliers.
seed: 0
noise_density:
  # sigma 1 mm per 100 Hz sample: 5x the good grade (the upper end of the ~0.1-2 mm dynamic errors
  # reported for laboratory systems, Merriaux et al., Sensors 17(7):1591, 2017)
  payload_position: 1.0e-4  # m/sqrt(Hz)
  payload_velocity: 2.5e-4  # (m/s)/sqrt(Hz): the good grade's filter, sigma_v/sigma_p = 2.5 1/s
  payload_attitude: 1.0e-4  # rad/sqrt(Hz): 5x good (marker noise over the same baseline)
  payload_rate: 5.24e-4  # (rad/s)/sqrt(Hz): ST L3G4200D gyro, 0.03 (deg/s)/sqrt(Hz) (datasheet)
  quad_attitude: 1.0e-4  # rad/sqrt(Hz)
  quad_rate: 5.24e-4  # (rad/s)/sqrt(Hz): L3G4200D
  cable_direction: 2.5e-4  # rad/sqrt(Hz): 5x good
  cable_rate: 1.0e-3  # (rad/s)/sqrt(Hz): 5x good
  cable_length: 1.0e-4  # m/sqrt(Hz): as the position
bias_walk:
  payload_rate: 1.0e-4  # (rad/s)/sqrt(s): ~3x the good grade (an older gyro's larger bias drift)
  quad_rate: 1.0e-4  # (rad/s)/sqrt(s)
