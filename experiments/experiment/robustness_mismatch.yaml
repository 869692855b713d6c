# @package _global_
# Issue 12 study (c): the controller's payload mass and inertia each uniformly within +-20 % of the
# plant's (conf/mismatch/mass_inertia_20.yaml, J0 scaled as a whole), drawn per sample by
# mismatch.seed, on top of monte_carlo.yaml's payload mass draw of the plant (so the controller is
# off by the mismatch draw from the plant's drawn mass); GC and DYGC, slow path and fast path at
# T = 12 s, 100 samples. The no-mismatch level is robustness_downwash's downwash=none condition.
#   cable-yaw run -m +experiment=robustness_mismatch hydra/launcher=joblib hydra.launcher.batch_size=16
defaults:
  - monte_carlo
  - _self_
hydra:
  sweep:
    dir: outputs/robustness/campaigns/mismatch
  sweeper:
    params:
      traj: slow,fast_feasible
      mismatch: mass_inertia_20
    mc:
      seeds: [mismatch.seed]
