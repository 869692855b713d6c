# @package _global_
# Tuned DYGC (issue 13): the attitude gains of DYGC, the tilt law on S2 (50) (k_b, k_wb; k_Ib and c_Ib
# stay Table 4's) and the yaw law on S1 (55) (k_y, k_wy, k_Iy; c_Iy stays Table 4's).
# Log-uniform bounds, each containing Table 4's value (2.5, 0.5, 0.3, 0.3, 5.0):
#   k_b  in [0.5, 3.5]   N m/rad: from 1/5 of Table 4 up to where, with k_wb at its top, the
#   k_wb in [0.1, 0.55]  N m s/rad  reference tilt error (5 deg, 0.5 rad/s) needs 1.37 of the 1.38 N
#                                   a hover rotor has (hydra.sweeper.hover_check)
#   k_y  in [0.03, 0.5]  N m/rad: from 1/10 of Table 4 up to where, with k_wy at its top, the
#   k_wy in [0.03, 0.39] N m s/rad  reference yaw error (5 deg, 0.1 rad/s) needs 1.38 N
#   k_Iy in [0.5, 20]    (55)/(62): a decade below Table 4 to 4x above (the integral starts at zero:
#                        not part of the hover check)
# The upper corner is checked before any trial; the same bounds are tune_gc's (the same gains).
#   cable-yaw run -m +experiment=tune_dygc hydra/launcher=joblib [traj=fast_feasible]
defaults:
  - tune
  - override /controller: dygc

hydra:
  sweeper:
    params:
      gains.kb: tag(log, interval(0.5, 3.5))
      gains.kwb: tag(log, interval(0.1, 0.55))
      gains.ky: tag(log, interval(0.03, 0.5))
      gains.kwy: tag(log, interval(0.03, 0.39))
      gains.kIy: tag(log, interval(0.5, 20.0))
