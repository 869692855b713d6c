# Per-rotor thrust-coefficient error (+-5 %) and time-constant spread (+-20 %), and 0.05 N of
# white thrust noise per rotor (std per 2 ms plant step; docs/MODEL.md §18.2).
seed: 0
thrust_coefficient: {dist: uniform, mode: relative, low: -0.05, high: 0.05}
time_constant: {dist: uniform, mode: relative, low: -0.2, high: 0.2}
thrust_noise_std: 0.05
