# @package _global_
# Tuning study (issue 13): Optuna over the attitude gains, through hydra/sweeper=cable_yaw_optuna
# (Hydra's Optuna sweeper with our validation and resumable study: hydra_plugins/cable_yaw_optuna).
# The sweeper is chosen on the command line (conf/config.yaml's own override of hydra/sweeper wins
# over an experiment's). The controller's search space is tune_gc / tune_dygc; this file holds what
# every study shares:
#   cable-yaw run -m +experiment=tune_gc hydra/sweeper=cable_yaw_optuna [traj=fast_feasible] [hydra/launcher=joblib]
#   cable-yaw run -m +experiment=tune_dygc hydra/sweeper=cable_yaw_optuna hydra/sweeper/sampler=cmaes
#   cable-yaw sweep-report outputs/multirun/tune/<controller>_<traj>
# Re-running the same command (same hydra.sweep.dir) resumes the study: n_trials is its total.

hydra:
  sweep:
    dir: outputs/multirun/tune/${controller.name}_${traj.name}
  sweeper:
    study_name: cable_yaw
    n_trials: 200
    n_jobs: 2  # trials asked per batch = the joblib launcher's 2 workers
    direction: minimize
    sampler:
      seed: 13  # same seed for GC and DYGC: the same random start-up trials in the unit box
    # Objective (cable_yaw/analysis/objective.py): the worst of the inner quadrotors' (Q2/Q3) tilt RMSE
    # over the evaluation window, deg. A diverged run: J = P + P (t_end - t_div)/t_end with P = 1000
    # (t_div clipped to [0, t_end]): between 1000 (held to the end) and 2000 (diverged at the switch),
    # above any completed run. Multi-objective: direction=[minimize,minimize] and
    # objective.metrics=[inner_tilt_rmse_deg,inner_heading_rmse_deg] (sampler nsgaii or motpe).
    objective:
      metrics: [inner_tilt_rmse_deg]
      penalty: 1000.0
    # No gain set of the search space may saturate the rotors at hover under this reference error
    # (cable_yaw/control/hover_headroom.py): checked at the box's upper corner before any trial (exit 2)
    # and for every trial. The hover rotor has 1.38 N of room before f_max = 4 N (Table 3 masses);
    # Table 4's gains use 1.10 N (tilt) and 0.94 N (yaw) of it for this error.
    hover_check:
      tilt_deg: 5.0
      tilt_rate: 0.5
      yaw_deg: 5.0
      yaw_rate: 0.1
sim:
  log: summary  # the metrics are those of a full log (docs/RUNLOG.md); ~1 % of the disk
