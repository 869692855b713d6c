# An example (docs/MODEL.md §19.1): a ground-station cooperative layer over a radio link, 10 ms
# in all: 6 ms transport delay of the commands to every quadrotor with +-2 ms uniform jitter, 4 ms
# +- 2 ms from the motion capture of the payload and the cables to the cooperative layer; the
# attitude layer reads its onboard IMU without delay. Multiples of the 2 ms plant step.
command: 0.006
command_jitter: 0.002
payload_sensing: 0.004
payload_sensing_jitter: 0.002
cable_sensing: 0.004
cable_sensing_jitter: 0.002
attitude_sensing: 0.0
seed: 0
