# @package _global_
# Stability margin (issue: reproduction): the fast path at periods T from 10 s (the paper's fast
# scenario) to 20 s, both controllers, both allocation readings, 150 s after the yaw switch.
hydra:
  sweep:
    dir: outputs/multirun/speed_sweep/${now:%Y-%m-%d_%H-%M-%S}
  sweeper:
    params:
      controller: gc,dygc
      traj: fast
      traj.period: 10,10.5,11,12,13,14,16,20
      controller.allocation: yaw_last,clip
      controller.yaw_antiwindup: conditional,none
