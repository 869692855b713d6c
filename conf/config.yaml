# cable-yaw run configuration. The schema (types, defaults, comments) is cable_yaw/config.py;
# these files select the options. Defaults that are readings of the paper rather than its
# literal text are marked "READING" (see docs/MODEL.md §15/§16 and docs/REPRODUCTION.md).
defaults:
  - run_schema
  - plant: elastic_exact
  - controller: dygc
  - gains: paper
  - traj: slow
  - disturbance: paper
  - wind: none
  - downwash: none
  - mismatch: none
  - actuators: none
  - delay: none
  - sensing: none
  - sim: default
  - override hydra/sweeper: cable_yaw  # Hydra's basic sweeper, composing each job once (hydra_plugins/)
  - _self_

eval:
  window: [0.0, "${sim.t_end}"]  # evaluate t in [0, t_end] s after the yaw switch (§11.7, Q22)

hydra:
  run:
    dir: outputs/runs/${now:%Y-%m-%d_%H-%M-%S.%f}_${controller.name}_${traj.name}  # sub-second; a run also locks its folder
  sweep:
    dir: outputs/multirun/${now:%Y-%m-%d_%H-%M-%S.%f}
    subdir: ${hydra.job.num}
  job:
    chdir: false
    name: cli  # the job's name (its log file cli.log): the task lives in cable_yaw/cli/app.py since the split
