# @package _global_
# Issue 12 study, an extra finding beside (d): the wind presets AS THEY ARE, mean wind included
# (4.87 / 9.73 / 14.60 m/s along +x at h = 1 m, conf/wind/), applied as a step at t = 0 on top of
# the turbulence; 20 samples (turbulence seeded per sample by wind.seed), GC and DYGC, both paths.
#   cable-yaw run -m +experiment=robustness_mean_wind hydra/launcher=joblib hydra.launcher.batch_size=16
defaults:
  - monte_carlo
  - _self_
hydra:
  sweep:
    dir: outputs/robustness/campaigns/mean_wind
  sweeper:
    params:
      traj: slow,fast_feasible
      wind: light,moderate,severe
    mc:
      samples: 20
      seeds: [wind.seed]
