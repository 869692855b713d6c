# No communication delays (the default): the controllers read the state of the current step and the
# attitude layer the cooperative layer's latest outputs.
command: 0.0
payload_sensing: 0.0
cable_sensing: 0.0
attitude_sensing: 0.0
