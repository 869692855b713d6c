# Conventional geometric PID on SO(3) (§9). The readings below are shared with dygc.
name: gc
allocation: yaw_last           # READING §16 (literal: clip)
yaw_antiwindup: conditional    # READING §16 (literal: none)
payload_att_gains: inertia_scaled  # READING Q1 (literal: moment)
cable_ff: fd
att_ff: fd
tau_f: 0.1
accel_source: pred
parallel_disturbance: projected  # READING Q8 (lost parallel mark)
gc_integral_weight: scalar
estimator_x0_scaling: over_m0    # READING Q9
