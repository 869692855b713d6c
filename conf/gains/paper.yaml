# Table 4 of the paper (docs/MODEL.md §12b). k_R0's yaw (body z) component is halved, as the paper says.
kx0: 15.0
kv0: 8.0
hx0: 0.5
cx0: 0.5
kR0: [5.5, 5.5, 2.75]
kW0: [2.0, 2.0, 2.0]
hR0: 0.5
cR0: 1.0
kq: 30.0
kw: 30.0
hxi: 1.0
cq: 0.5
kb: 2.5
kwb: 0.5
kIb: 0.02
cIb: 1.0
ky: 0.3
kwy: 0.3
kIy: 5.0
cIy: 3.0
