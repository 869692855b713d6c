# Issue 12 study (b), grade 4 of 4 (mocap_imu = good, typical, degraded, poor): no motion capture,
# outdoor RTK-GNSS positions and velocities of every body and a low-grade gyro. Densities N per
# sqrt(Hz) (per-sample sigma N sqrt(f), f = 100 Hz payload and cables, 500 Hz quadrotors;
# docs/MODEL.md §19.2); bias random walks per sqrt(s). White noise only, at the layers' rates (a
# GNSS receiver's 10-20 Hz output and its correlated errors are not modelled).
seed: 0
noise_density:
  payload_position: 1.0e-3  # m/sqrt(Hz): sigma 1 cm per sample, u-blox ZED-F9P RTK 0.01 m + 1 ppm CEP (datasheet)
  payload_velocity: 5.0e-3  # (m/s)/sqrt(Hz): sigma 5 cm/s, ZED-F9P velocity accuracy 0.05 m/s (datasheet)
  payload_attitude: 1.75e-4  # rad/sqrt(Hz): sigma 0.1 deg per 100 Hz sample, an AHRS's attitude noise
  payload_rate: 8.7e-4  # (rad/s)/sqrt(Hz): Analog Devices ADXRS620, 0.05 (deg/s)/sqrt(Hz) (datasheet)
  quad_attitude: 1.75e-4  # rad/sqrt(Hz): as the payload attitude
  quad_rate: 8.7e-4  # (rad/s)/sqrt(Hz): ADXRS620
  cable_direction: 1.4e-3  # rad/sqrt(Hz): two 1 cm positions ~1 m apart, sqrt(2) x 0.01 rad per sample
  cable_rate: 7.0e-3  # (rad/s)/sqrt(Hz): two 5 cm/s velocities over ~1 m, sqrt(2) x 0.05 rad/s
  cable_length: 1.4e-3  # m/sqrt(Hz): the distance of two 1 cm positions
bias_walk:
  payload_rate: 3.0e-4  # (rad/s)/sqrt(s): 10x the good grade
  quad_rate: 3.0e-4  # (rad/s)/sqrt(s)
