# Every parameter of the controller's model offset or drawn (an example of each form).
seed: 1
inertia_scaling: independent
payload_mass: {dist: fixed, mode: relative, value: 0.1}  # the controller believes m0 is 10 % heavier
payload_inertia: {dist: truncnormal, mode: relative, mean: 0.0, std: 0.1, low: -0.3, high: 0.3}
quad_mass: {dist: normal, mode: relative, mean: 0.0, std: 0.05}
quad_inertia: {dist: lognormal, mode: relative, mean: 0.0, std: 0.1}
attachment_points: {dist: normal, mode: absolute, mean: 0.0, std: 0.005}  # m
cable_length: {dist: uniform, mode: absolute, low: -0.02, high: 0.02}  # m
cable_stiffness: {dist: uniform, mode: relative, low: -0.3, high: 0.3}
cable_damping: {dist: uniform, mode: relative, low: -0.3, high: 0.3}
torque_coefficient: {dist: normal, mode: relative, mean: 0.0, std: 0.1}
rotor_time_constant: {dist: fixed, mode: absolute, value: -0.01}  # s
