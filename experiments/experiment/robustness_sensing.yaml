# @package _global_
# Issue 12 study (b): sensing noise from a good to a poor grade (conf/sensing/: mocap_imu = good,
# typical, degraded, poor; each density justified there), white noise and bias walks seeded per
# sample by sensing.seed, GC and DYGC, slow path and fast path at T = 12 s, 100 samples, each with
# monte_carlo.yaml's payload mass draw. The perfect-sensing level is robustness_downwash's
# downwash=none condition (the same samples).
#   cable-yaw run -m +experiment=robustness_sensing hydra/launcher=joblib hydra.launcher.batch_size=16
defaults:
  - monte_carlo
  - _self_
hydra:
  sweep:
    dir: outputs/robustness/campaigns/sensing
  sweeper:
    params:
      traj: slow,fast_feasible
      sensing: mocap_imu,typical,degraded,poor
    mc:
      seeds: [sensing.seed]
