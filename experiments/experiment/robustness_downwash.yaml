# @package _global_
# Issue 12 study (e), and the study's nominal condition: rotor downwash on the rod off / on
# (docs/MODEL.md §17.4), GC and DYGC, slow path and fast path at T = 12 s, 100 samples. No randomness
# of its own: each sample keeps monte_carlo.yaml's nuisance draw (payload mass +-10 %, truncated
# normal, known to the controller), so each condition is a distribution. Its downwash=none condition
# is the nominal (zero) level of the delay, sensing and mismatch campaigns too (same mc.seed, hence
# the same payload mass in sample k of every campaign: common random numbers across campaigns).
#   cable-yaw run -m +experiment=robustness_downwash hydra/launcher=joblib hydra.launcher.batch_size=16
#   experiments/robustness_study.py (all five campaigns and the summary; docs/REPRODUCTION.md §9)
defaults:
  - monte_carlo
  - _self_
hydra:
  sweep:
    dir: outputs/robustness/campaigns/downwash
  sweeper:
    params:
      traj: slow,fast_feasible
      downwash: none,momentum
