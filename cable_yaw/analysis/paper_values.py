"""The paper's published numbers (Tables 5 and 6 of Masuda & Sekiyama, Drones 2026, 10, 194),
typed in from the paper for side-by-side comparison only. Nothing in the model, the controllers
or the metrics reads these values."""

from __future__ import annotations

# (conventional GC, proposed DYGC, improvement %) in the paper's row order
TABLE5_SLOW = {
    "payload_x": (0.027, 0.028, -3.7),
    "payload_y": (0.011, 0.011, 0.0),
    "payload_z": (0.019, 0.006, 68.4),
    "payload_tilt": (0.77, 0.66, 14.3),
    "payload_heading": (2.33, 2.33, 0.0),
    "q1_tilt": (3.01, 3.15, -4.7),
    "q1_heading": (6.79, 6.94, -2.2),
    "q2_tilt": (12.99, 2.27, 82.5),
    "q2_heading": (16.72, 9.17, 45.2),
    "q3_tilt": (12.56, 2.34, 81.4),
    "q3_heading": (14.98, 9.11, 39.2),
    "q4_tilt": (3.26, 3.14, 3.7),
    "q4_heading": (7.19, 7.20, -0.1),
    "swing_rms": (1.69, 1.72, -1.8),
    "swing_max": (3.80, 3.79, 0.3),
}

TABLE6_FAST = {
    "payload_x": (0.090, 0.100, -10.5),
    "payload_y": (0.035, 0.038, -8.3),
    "payload_z": (0.092, 0.040, 56.9),
    "payload_tilt": (5.26, 4.95, 5.8),
    "payload_heading": (10.12, 10.74, -6.1),
    "q1_tilt": (13.59, 14.85, -9.3),
    "q1_heading": (12.64, 13.46, -6.5),
    "q2_tilt": (23.70, 10.70, 54.9),
    "q2_heading": (29.85, 17.04, 42.9),
    "q3_tilt": (25.26, 10.64, 57.9),
    "q3_heading": (27.12, 17.03, 37.2),
    "q4_tilt": (13.94, 15.11, -8.4),
    "q4_heading": (13.42, 13.96, -4.0),
    "swing_rms": (6.13, 6.49, -5.9),
    "swing_max": (13.12, 12.17, 7.2),
}
