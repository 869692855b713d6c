# An example (docs/MODEL.md §19.2), a good laboratory grade: motion capture of positions and
# attitudes (sub-millimetre), velocities from its filtered differences, onboard MEMS-gyro rates.
# Noise densities per sqrt(Hz) (sigma = N sqrt(f) at the sample rate f of the layer reading it: 100 Hz payload and cables, 500 Hz quadrotors); bias random
# walks per sqrt(s).
seed: 0
noise_density:
  payload_position: 2.0e-5  # m/sqrt(Hz): sigma 0.2 mm per 100 Hz sample
  payload_velocity: 5.0e-5  # (m/s)/sqrt(Hz): sigma 0.5 mm/s per 100 Hz sample (2e-4 diverges, §19.3)
  payload_attitude: 2.0e-5  # rad/sqrt(Hz)
  payload_rate: 1.5e-4  # (rad/s)/sqrt(Hz): 0.009 (deg/s)/sqrt(Hz), a consumer MEMS gyro
  quad_attitude: 2.0e-5  # rad/sqrt(Hz)
  quad_rate: 1.5e-4  # (rad/s)/sqrt(Hz)
  cable_direction: 5.0e-5  # rad/sqrt(Hz) (from the quadrotor and attachment positions)
  cable_rate: 2.0e-4  # (rad/s)/sqrt(Hz)
  cable_length: 2.0e-5  # m/sqrt(Hz)
bias_walk:
  payload_rate: 3.0e-5  # (rad/s)/sqrt(s)
  quad_rate: 3.0e-5  # (rad/s)/sqrt(s)
