"""Feed-forward derivatives by filtered finite differences (``docs/MODEL.md`` §5.6, §8.1).

The "dirty derivative" D_k = (tau_f D_{k-1} + (x_k - x_{k-1})) / (tau_f + dt): a backward
difference through a first-order low-pass of time constant tau_f. For rotations the increment
x_k - x_{k-1} is log(R_{k-1}^T R_k), which makes the same filter a low-passed body rate.
"""

from __future__ import annotations

from cable_yaw._jit import jit


@jit(inline="always")
def dirty_derivative3(prev, increment, tau_f, dt):
    """One step of the dirty derivative for a 3-vector: ``prev`` D_{k-1}, ``increment``
    x_k - x_{k-1} (3-tuples), ``tau_f`` and ``dt`` in s. Returns D_k."""
    k = 1.0 / (tau_f + dt)
    return (
        (tau_f * prev[0] + increment[0]) * k,
        (tau_f * prev[1] + increment[1]) * k,
        (tau_f * prev[2] + increment[2]) * k,
    )
