# @package _global_
# Gain robustness (issue: sweeps). The paper says retuning GC "within the tested range of gain settings"
# did not remove the tilt-error growth of Q2/Q3. Sweep the roll/pitch and yaw gains around Table 4
# (k_b = 2.5, k_wb = 0.5, k_y = 0.3, k_wy = 0.3) for GC and DYGC on both trajectories.
#   cable-yaw run -m +experiment=gain_robustness [hydra/launcher=joblib]
#   cable-yaw sweep-report outputs/multirun/gain_robustness/<date>
# 2 x 2 x 3^4 = 324 runs.
hydra:
  sweep:
    dir: outputs/multirun/gain_robustness/${now:%Y-%m-%d_%H-%M-%S}
  sweeper:
    params:
      controller: gc,dygc
      traj: slow,fast
      gains.kb: 1.5,2.5,4.0
      gains.kwb: 0.3,0.5,0.8
      gains.ky: 0.1,0.3,1.0
      gains.kwy: 0.1,0.3,1.0
