# Issue 12 study (b), grade 2 of 4 (mocap_imu = good, typical, degraded, poor): a typical laboratory
# motion capture in a room-sized volume and a mid-range MEMS IMU. Densities N per sqrt(Hz): the
# per-sample sigma is N sqrt(f), f = 100 Hz (payload, cables) or 500 Hz (quadrotors) (docs/MODEL.md
# §19.2); bias random walks per sqrt(s). Only datasheet-type white noise: no vibration, no outliers.
seed: 0
noise_density:
  # sigma 0.5 mm per 100 Hz sample: 2.5x the good grade's 0.2 mm (OptiTrack Prime 13 specifies
  # +-0.2 mm 3D accuracy in its calibrated volume; dynamic errors of moving bodies of a few tenths of
  # a mm to ~2 mm are reported for Vicon systems, Merriaux et al., Sensors 17(7):1591, 2017)
  payload_position: 5.0e-5  # m/sqrt(Hz)
  payload_velocity: 1.25e-4  # (m/s)/sqrt(Hz): the good grade's filter on differences, sigma_v/sigma_p = 2.5 1/s
  payload_attitude: 5.0e-5  # rad/sqrt(Hz): scales with the marker noise over the same baseline (2.5x good)
  payload_rate: 2.44e-4  # (rad/s)/sqrt(Hz): Bosch BMI088 gyro, 0.014 (deg/s)/sqrt(Hz) (datasheet)
  quad_attitude: 5.0e-5  # rad/sqrt(Hz): as the payload attitude
  quad_rate: 2.44e-4  # (rad/s)/sqrt(Hz): BMI088
  cable_direction: 1.25e-4  # rad/sqrt(Hz): from two marker positions ~1 m apart, 2.5x good
  cable_rate: 5.0e-4  # (rad/s)/sqrt(Hz): 2.5x good
  cable_length: 5.0e-5  # m/sqrt(Hz): as the position
bias_walk:
  payload_rate: 3.0e-5  # (rad/s)/sqrt(s): as the good grade
  quad_rate: 3.0e-5  # (rad/s)/sqrt(s)
