"""Simulation, pure compute: the compiled integrator and loops, and prepare/simulate around them
(no files, no metrics: those are in :mod:`cable_yaw.runs`)."""
