"""The sampled-data closed loop linearised (issue 11): local coordinates of the whole loop state,
finite-difference Jacobians of the one-period (or one-lap) map, eigenvalues named in physical
terms, parameter sweeps.

This package sits above :mod:`cable_yaw.sim`: it drives the compiled loop
(:func:`cable_yaw.sim.closed_loop.run_chunk`) from copies of its state; ``sim/``, ``control/`` and
``plant/`` never import it. Method: ``docs/STABILITY.md``.
"""

from __future__ import annotations


def linearise(cfg, at: str = "hover", **kwargs):
    """:func:`cable_yaw.stability.operating_points.linearise` (the Python API ``cy.linearise``)."""
    from cable_yaw.stability.operating_points import linearise as _linearise

    return _linearise(cfg, at=at, **kwargs)
