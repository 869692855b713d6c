# @package _global_
# The ambiguous readings of docs/MODEL.md §15 for both controllers on both trajectories: the tool
# the reproduction report uses. Full factorial: 2 x 2 x 3 x 2 x 2 x 3 x 2 x 2 = 576 runs.
#   cable-yaw run -m +experiment=ambiguities hydra/launcher=joblib
hydra:
  sweep:
    dir: outputs/multirun/ambiguities/${now:%Y-%m-%d_%H-%M-%S}
  sweeper:
    params:
      controller: gc,dygc
      traj: slow,fast_feasible
      controller.tau_f: 0.05,0.1,0.15
      controller.allocation: clip,yaw_last
      controller.yaw_antiwindup: none,conditional
      controller.payload_att_gains: inertia_scaled,moment,per_axis
      sim.attitude_hz: 100,500
      plant: elastic_exact,paper_rigid_coupled
