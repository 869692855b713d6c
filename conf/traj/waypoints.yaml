defaults:
  - schema_waypoints
  - _self_

# A waypoint path (septic spline, at rest at both ends; cable_yaw/scenario/waypoints.py). Points are
# inertial [x, y, z] in m with e3 down (z = -altitude); t = times[0] at the end of the hover.
name: waypoints
points: [[0.0, 0.0, -1.0], [2.0, 1.0, -1.5], [0.0, 2.0, -1.0], [-2.0, 1.0, -1.5], [0.0, 0.0, -1.0]]
times: [0.0, 6.0, 12.0, 18.0, 24.0]
yaw_mode: fixed
