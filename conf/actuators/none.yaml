# The rotors are what the allocation assumes (docs/MODEL.md "Actuator errors").
seed: 0
thrust_noise_std: 0.0
