"""cable-yaw: cooperative cable-suspended payload transport with decoupled-yaw quadrotor control.

Public API (no Hydra needed): :class:`Plant` (build, initialise, step, simulate),
:class:`PlantConfig`, :class:`IntegratorConfig`, :func:`make_plant_params`, :class:`ParameterError`.
"""

from cable_yaw.config import IntegratorConfig, PlantConfig
from cable_yaw.params import ParameterError, PlantParams, make_plant_params, make_step_params
from cable_yaw.plant.state import StateView, hover_state, state_size
from cable_yaw.sim.plant_sim import OpenLoopResult, Plant

__version__ = "0.1.0"

__all__ = [
    "IntegratorConfig",
    "OpenLoopResult",
    "ParameterError",
    "Plant",
    "PlantConfig",
    "PlantParams",
    "StateView",
    "hover_state",
    "make_plant_params",
    "make_step_params",
    "state_size",
]
