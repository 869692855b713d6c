# @package _global_
# Issue 12 study (a): transport delay of the cooperative layer's commands to every quadrotor
# (delay.command, docs/MODEL.md §19.1) of 10 ... 50 ms, each with +-2 ms uniform jitter (a multiple of
# the 2 ms plant step; its draws seeded per sample by delay.seed), GC and DYGC, slow path and fast path
# at T = 12 s, 100 samples, each with monte_carlo.yaml's payload mass draw. The 0 ms level (no jitter
# can be: J <= D) is robustness_downwash's downwash=none condition (the same samples).
#   cable-yaw run -m +experiment=robustness_delay hydra/launcher=joblib hydra.launcher.batch_size=16
defaults:
  - monte_carlo
  - _self_
delay:  # the sweep sets command; 10 ms here so that a single run of the experiment composes
  command: 0.01
  command_jitter: 0.002
hydra:
  sweep:
    dir: outputs/robustness/campaigns/delay
  sweeper:
    params:
      traj: slow,fast_feasible
      delay.command: 0.01,0.02,0.03,0.04,0.05
    mc:
      seeds: [delay.seed]
