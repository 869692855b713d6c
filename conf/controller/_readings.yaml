# The readings shared by every attitude controller (each controller's file pulls this in as its
# first defaults entry and holds only what is its own). READING: a reading of the paper rather
# than its literal text (docs/MODEL.md §15/§16, docs/REPRODUCTION.md).
allocation: yaw_last           # READING §16 (literal: clip)
yaw_antiwindup: conditional    # READING §16 (literal: none)
payload_att_gains: inertia_scaled  # READING Q1 (literal: moment)
cable_ff: fd
att_ff: fd
tau_f: 0.1
accel_source: pred             # Q11 (A-pred); also oracle, pred_dist, measured_fd
parallel_disturbance: projected  # READING Q8 (lost parallel mark)
gc_integral_weight: scalar
estimator_x0_scaling: over_m0    # READING Q9
attitude_integral: euler
