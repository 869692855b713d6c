# The rotors are what the allocation assumes (docs/MODEL.md §18.2).
seed: 0
thrust_noise_std: 0.0
