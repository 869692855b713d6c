# The paper's literal "controller updated at 100 Hz" for both layers (unstable at hover in a prototype, §10).
t_end: 150.0
log_hz: 100.0
cooperative_hz: 100.0
attitude_hz: 100.0
