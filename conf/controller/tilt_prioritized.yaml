# Tilt-prioritized quaternion attitude control (Brescianini & D'Andrea, IEEE TCST 2020;
# cable_yaw/control/tilt_prioritized.py). Its gains are angular-acceleration gains at the
# bandwidth of the paper's Table 4 attitude gains: p_xy = k_b/J_xx, d_xy = k_wb/J_xx,
# p_z = k_y/J_zz, d_z = k_wy/J_zz (k_b = 2.5, k_wb = 0.5, k_y = k_wy = 0.3, J = diag(0.00250,
# 0.00251, 0.00432)), so that near hover its loop has GC's PD poles (no integral term).
defaults:
  - _readings
  - _self_

name: tilt_prioritized
params:
  p_xy: 1000.0  # 1/s^2: tilt (omega_n = 31.6 rad/s)
  d_xy: 200.0   # 1/s
  p_z: 69.44    # 1/s^2: yaw (omega_n = 8.3 rad/s)
  d_z: 69.44    # 1/s
