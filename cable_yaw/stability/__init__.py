"""The sampled-data closed loop linearised (issue 11): local coordinates of the whole loop state
(:mod:`.state_vector`), finite-difference Jacobians of the one-period or one-lap map
(:mod:`.linearise`), operating points (:mod:`.operating_points`), modes named in physical terms
(:mod:`.modes`), output (:mod:`.report`), parameter sweeps (:mod:`.sweep`), the CLI front end.

This package sits above :mod:`cable_yaw.sim`: it drives the compiled loop
(:func:`cable_yaw.sim.closed_loop.run_chunk`) from copies of its state; ``sim/``, ``control/`` and
``plant/`` never import it. Python API: ``cable_yaw.linearise(cfg, at=...)``. Method:
``docs/STABILITY.md``.
"""
