# Momentum-theory jet below each quadrotor acting on the rod by drag (docs/MODEL.md §17.4).
enabled: true
