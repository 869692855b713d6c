# Proposed: decoupled-yaw geometric control on S2 x S1 (§8); gains: Table 4 (gains/paper.yaml).
defaults:
  - _readings
  - _self_

name: dygc
