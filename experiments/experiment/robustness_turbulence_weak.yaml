# @package _global_
# Beside issue 12 study (d): the MIL-F-8785C "light" preset already diverges under both controllers
# (docs/REPRODUCTION.md §9), so the same Dryden forms at weaker intensities, W20 = 2, 4, 6 m/s
# (3.9, 7.8, 11.7 kt; light is 15 kt = 7.72 m/s), turbulence alone (wind.mean = 0), seeded per
# sample by wind.seed; GC and DYGC, slow path and fast path at T = 12 s, 100 samples, each with
# monte_carlo.yaml's payload mass draw. Its zero level is robustness_turbulence's wind=calm.
#   cable-yaw run -m +experiment=robustness_turbulence_weak hydra/launcher=joblib hydra.launcher.batch_size=16
defaults:
  - monte_carlo
  - _self_
wind:
  mean: [0.0, 0.0, 0.0]
hydra:
  sweep:
    dir: outputs/robustness/campaigns/turbulence_weak
  sweeper:
    params:
      traj: slow,fast_feasible
      wind: light
      wind.w20: 2.0,4.0,6.0
    mc:
      seeds: [wind.seed]
