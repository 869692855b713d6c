# @package _global_
# The small version of gain_robustness that `make sweep` runs in a few minutes: the yaw and
# roll/pitch stiffness around Table 4 on the slow trajectory, both controllers (18 runs).
hydra:
  sweep:
    dir: outputs/multirun/gain_robustness_small/${now:%Y-%m-%d_%H-%M-%S}
  sweeper:
    params:
      controller: gc,dygc
      traj: slow
      gains.kb: 1.5,2.5,4.0
      gains.ky: 0.1,0.3,1.0
