"""Typed configuration schemas (plain dataclasses).

These are the structured-config schemas the Hydra CLI registers, and they are also what the core
library takes directly: nothing here imports Hydra. Defaults are the paper's Table 3
(``equations.md`` §12) and the recommended readings of §15/§16; every field that is a reading
rather than the paper's literal text says so in its comment.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

PLANT_MODELS = ("elastic_exact", "paper_rigid_coupled")
INTEGRATORS = ("rkmk4", "rk4_projected")


def _paper_attachment_points() -> list[list[float]]:
    # Payload body frame, m. Top face z = -0.1 (e3 down); x-pattern (+, -, -, +) (§12, §16 reading).
    return [[0.10, -0.90, -0.10], [-0.10, -0.30, -0.10], [-0.10, 0.30, -0.10], [0.10, 0.90, -0.10]]


@dataclass
class PlantConfig:
    """Physical parameters of the plant (Table 3, SI units)."""

    model: str = (
        "elastic_exact"  # "elastic_exact" (Model A, §4.2; reading) | "paper_rigid_coupled" (Model B, §4.1)
    )
    cable_unilateral: bool = (
        False  # False: bilateral spring (paper-literal, §4.3); True: slack cables push nothing
    )
    payload_mass: float = 1.87  # m0, kg
    payload_inertia: Any = field(
        default_factory=lambda: [0.5111, 0.0125, 0.5111]
    )  # J0, kg m^2: diag (3) or 3x3
    quad_mass: float = 0.60  # m_i, kg (same for every quadrotor)
    quad_inertia: Any = field(default_factory=lambda: [0.00250, 0.00251, 0.00432])  # J_i, diag (3) or 3x3
    attachment_points: Any = field(default_factory=_paper_attachment_points)  # rho_i, (n, 3), payload body, m
    arm_length: float = 0.15  # d, m (lever arm of the X mixer is d / sqrt(2))
    torque_coefficient: float = 0.015  # c_tau_f, m (reactive torque / thrust)
    rotor_time_constant: float = 0.033  # tau_m, s (60)
    rotor_thrust_max: float = 4.0  # f_max, N per rotor (lower bound 0)
    cable_length: float = 0.8  # l0, m (natural length)
    cable_stiffness: float = 10000.0  # k, N/m
    cable_damping: float = 70.0  # c, N s/m
    gravity: float = 9.81  # g, m/s^2 (not given in the paper; assumption Q23)


@dataclass
class IntegratorConfig:
    """Fixed-step integration of the plant (§3 K2, §10)."""

    method: str = (
        "rkmk4"  # "rkmk4" (Munthe-Kaas RK4 on the groups) | "rk4_projected" (embedded RK4 + projection)
    )
    step: float = 0.002  # h, s (500 Hz)
