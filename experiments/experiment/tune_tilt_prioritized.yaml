# @package _global_
# Tuned tilt-prioritized control (issue 13; cable_yaw/control/tilt_prioritized.py): its four
# angular-acceleration gains (controller.params), the same moment box as tune_gc / tune_dygc at
# hover. The law's moment near hover is J (p e + d omega), so p_xy = k_b / J_xx, d_xy = k_wb / J_xx,
# p_z = k_y / J_zz, d_z = k_wy / J_zz with J_xx = 0.00250, J_zz = 0.00432 kg m^2 (Table 3) map the
# GC box onto these bounds (log-uniform, each containing the default):
#   p_xy in [200, 1400]  1/s^2  (k_b  0.5 .. 3.5  N m/rad)
#   d_xy in [40, 220]    1/s    (k_wb 0.1 .. 0.55 N m s/rad)
#   p_z  in [6.9, 115]   1/s^2  (k_y  0.03 .. 0.5 N m/rad)
#   d_z  in [6.9, 90]    1/s    (k_wy 0.03 .. 0.39 N m s/rad)
# The GC box's upper corner is the one the hover check admits (tune_gc.yaml); that check reads
# gains.*, which this controller does not use, so it is switched off here and the bound is the
# mapping above (argued, not checked per trial). The law has no integral term.
#   cable-yaw run -m +experiment=tune_tilt_prioritized hydra/sweeper=cable_yaw_optuna hydra/launcher=joblib
defaults:
  - tune
  - override /controller: tilt_prioritized

hydra:
  sweeper:
    hover_check: null
    params:
      controller.params.p_xy: tag(log, interval(200.0, 1400.0))
      controller.params.d_xy: tag(log, interval(40.0, 220.0))
      controller.params.p_z: tag(log, interval(6.9, 115.0))
      controller.params.d_z: tag(log, interval(6.9, 90.0))
