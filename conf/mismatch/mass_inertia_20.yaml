# Issue 12 study (c): payload mass and inertia uniformly within +-20 % of the plant's, drawn with
# the seed; J0's principal moments scaled together (its shape kept). Sweep the seed for a study.
seed: 0
inertia_scaling: together
payload_mass: {dist: uniform, mode: relative, low: -0.2, high: 0.2}
payload_inertia: {dist: uniform, mode: relative, low: -0.2, high: 0.2}
