# @package _global_
# Monte Carlo (issue 12): N samples x the conditions below. Sample k draws every key of
# hydra.sweeper.mc.draws from its distribution and sets every key of hydra.sweeper.mc.seeds to an
# integer seed, the same for every condition of sample k (common random numbers), from
# SeedSequence(mc.seed, (k, key)): sample k is the same whatever N, launcher or order
# (cable_yaw/monte_carlo.py). Each job is an ordinary run whose overrides carry its values.
#   cable-yaw run -m +experiment=monte_carlo hydra/launcher=joblib hydra.launcher.batch_size=16 \
#       [hydra.sweeper.mc.samples=500]   (batch_size: joblib ships 16 jobs per task, ~0.05 s CPU less per job)
#   cable-yaw mc-report outputs/multirun/monte_carlo/<date>
# Default: 100 samples x {GC, DYGC} on the slow path, the payload mass +-10 % (truncated normal,
# std 5 %), summary logs (the report needs only the metrics). Add the effects' seeds when they exist,
# e.g. hydra.sweeper.mc.seeds=[wind.seed,sensing.seed].
# Lean jobs (~0.03 s of CPU less per job, a third of Hydra's per-job work): no .hydra/ record and
# no Hydra job log per job (the run's log holds its overrides and config; mc.json the campaign).
defaults:
  - override /hydra/job_logging: none
sim:
  log: summary
hydra:
  output_subdir: null
  sweep:
    dir: outputs/multirun/monte_carlo/${now:%Y-%m-%d_%H-%M-%S}
  sweeper:
    params:
      controller: gc,dygc
      traj: slow
    mc:
      seed: 0
      samples: 100
      seeds: []
      draws:
        plant:
          payload_mass: {dist: truncnormal, mean: 1.87, std: 0.0935, low: 1.683, high: 2.057}
