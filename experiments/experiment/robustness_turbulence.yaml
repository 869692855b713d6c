# @package _global_
# Issue 12 study (d): Dryden turbulence (MIL-F-8785C low altitude, docs/MODEL.md §17.2) light /
# moderate / severe ALONE: the presets' mean wind is set to 0 here (applied as a step at t = 0 it is
# another experiment: robustness_mean_wind). wind=calm (still air, the drag of the bodies' own
# motion) is the zero level, so that only the turbulence differs. Turbulence seeded per sample by
# wind.seed; GC and DYGC, slow path and fast path at T = 12 s, 100 samples, each with
# monte_carlo.yaml's payload mass draw.
#   cable-yaw run -m +experiment=robustness_turbulence hydra/launcher=joblib hydra.launcher.batch_size=16
defaults:
  - monte_carlo
  - _self_
wind:
  mean: [0.0, 0.0, 0.0]
hydra:
  sweep:
    dir: outputs/robustness/campaigns/turbulence
  sweeper:
    params:
      traj: slow,fast_feasible
      wind: calm,light,moderate,severe
    mc:
      seeds: [wind.seed]
