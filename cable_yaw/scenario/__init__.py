"""The scenario (``docs/MODEL.md`` §11): desired payload trajectory, heading commands, disturbances.

* :mod:`~cable_yaw.scenario.reference`: the trajectory contract (:class:`Trajectory`), the
  generic preparatory phase and the reference table the loop hands to the controller.
* :mod:`~cable_yaw.scenario.trajectories`: the registry (``traj.kind``) -> :func:`make_trajectory`:
  :mod:`~cable_yaw.scenario.figure_eight` (the kernels of :mod:`~cable_yaw.scenario.trajectory`:
  preparatory phase (§11.3), figure-eight (56)/(57), heading (58)),
  :mod:`~cable_yaw.scenario.waypoints` (septic spline through points) and
  :mod:`~cable_yaw.scenario.step` (hover and step).
* :mod:`~cable_yaw.scenario.heading`: the parameters of the quadrotor heading commands b1d,i
  (§11.4; the law: :mod:`cable_yaw.control.heading`).
* :mod:`~cable_yaw.scenario.disturbance`: the disturbances (59) (§11.5).

Each ``make_*_params`` validates a config dataclass of :mod:`cable_yaw.config` and returns a
``NamedTuple`` for the compiled kernels (or raises :class:`cable_yaw.params.ParameterError`).
"""

from cable_yaw.scenario.disturbance import (
    DisturbanceParams,
    disturbance,
    disturbance_np,
    make_disturbance_params,
)
from cable_yaw.scenario.heading import (
    VIEWPOINT_FROM_ACTUAL,
    VIEWPOINT_FROM_DESIRED,
    HeadingParams,
    make_heading_params,
)
from cable_yaw.scenario.reference import PreparedPath, Trajectory, build_reference_table
from cable_yaw.scenario.trajectories import make_trajectory, trajectory_builders
from cable_yaw.scenario.trajectory import (
    PREP_LITERAL,
    PREP_SMOOTH,
    TrajParams,
    make_traj_params,
    payload_attitude_reference,
    payload_heading,
    payload_reference,
    sample_payload_reference,
    t_of_tau,
)

__all__ = [
    "PREP_LITERAL",
    "PREP_SMOOTH",
    "VIEWPOINT_FROM_ACTUAL",
    "VIEWPOINT_FROM_DESIRED",
    "DisturbanceParams",
    "HeadingParams",
    "PreparedPath",
    "Trajectory",
    "TrajParams",
    "build_reference_table",
    "disturbance",
    "disturbance_np",
    "make_disturbance_params",
    "make_heading_params",
    "make_traj_params",
    "make_trajectory",
    "payload_attitude_reference",
    "payload_heading",
    "payload_reference",
    "sample_payload_reference",
    "t_of_tau",
    "trajectory_builders",
]
