# 500 Hz plant (RKMK4), 100 Hz cooperative layer, 500 Hz attitude layer (READING Q2; literal: 100 Hz).
t_end: 150.0
log_hz: 100.0
cooperative_hz: 100.0
attitude_hz: 500.0
