defaults:
  - schema_step
  - _self_

# Hover, then a smoothed (S7, C^3) step of the payload position at t = 0 (cable_yaw/scenario/step.py).
name: step
position: [0.0, 0.0, -1.0]  # hover point, inertial m, e3 down
direction: [1.0, 0.0, 0.0]
size: 0.5  # m
rise_time: 2.0  # s
