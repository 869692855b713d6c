# Conventional geometric PID on SO(3) (§9); gains: Table 4 (gains/paper.yaml), (63).
defaults:
  - _readings
  - _self_

name: gc
