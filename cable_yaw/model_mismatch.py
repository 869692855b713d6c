"""The controller's model of the plant (issue 12, effect 3; docs/MODEL.md §18.1).

:func:`make_controller_model` turns a :class:`~cable_yaw.config.MismatchConfig` and the plant's
:class:`~cable_yaw.params.PlantParams` into the bundle the cooperative and attitude layers read
(same type): without any spec it *is* the plant's bundle (the same object, so every default log
is bit-identical); otherwise the plant's values offset or drawn per the specs
(:mod:`cable_yaw.distributions`), with the derived values (J0^-1, J_i^-1, and, in the control
parameters, P^dagger of (32)) recomputed by :func:`cable_yaw.params.with_model`.

Inertias are relative only: ``inertia_scaling = together`` scales all principal moments of an
inertia by one factor (1 + x) (its shape and principal axes kept, so it stays a rigid body's),
``independent`` each principal moment by its own factor in the plant inertia's principal axes
(positive definite for factors > 0; the triangle inequality may be violated by a model).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from cable_yaw import distributions as dd
from cable_yaw import registry as R
from cable_yaw.config import MismatchConfig
from cable_yaw.params import PlantParams, with_model
from cable_yaw.validate import choice

# field -> (PlantParams name, stream key, allowed modes, strict positivity (None: free)); the
# stream keys are fixed (never positions), so adding a field changes no other field's draws
FIELDS: dict[str, tuple[str, int, tuple[int, ...], bool | None]] = {
    "payload_mass": ("m0", 0, (dd.RELATIVE, dd.ABSOLUTE), True),
    "payload_inertia": ("J0", 1, (dd.RELATIVE,), True),
    "quad_mass": ("m", 2, (dd.RELATIVE, dd.ABSOLUTE), True),
    "quad_inertia": ("J", 3, (dd.RELATIVE,), True),
    "attachment_points": ("rho", 4, (dd.ABSOLUTE,), None),
    "cable_length": ("l0", 5, (dd.RELATIVE, dd.ABSOLUTE), True),
    "cable_stiffness": ("k", 6, (dd.RELATIVE, dd.ABSOLUTE), True),
    "cable_damping": ("c", 7, (dd.RELATIVE, dd.ABSOLUTE), False),
    "torque_coefficient": ("c_tau", 8, (dd.RELATIVE, dd.ABSOLUTE), True),
    "rotor_time_constant": ("tau_m", 9, (dd.RELATIVE, dd.ABSOLUTE), True),
}
INDEPENDENT = R.INERTIA_SCALING.id("independent")


def _scaled_inertia(J: np.ndarray, f: np.ndarray) -> np.ndarray:
    """J (3, 3) with its principal moments multiplied by f (3,) in its principal axes (a diagonal
    J directly, so that f = 1 returns J bit for bit)."""
    if np.count_nonzero(J - np.diag(np.diag(J))) == 0:
        return np.diag(np.diag(J) * f)
    lam, V = np.linalg.eigh(J)
    return (V * (lam * f)) @ V.T


def make_controller_model(cfg: MismatchConfig, P: PlantParams) -> tuple[PlantParams, dict[str, Any] | None]:
    """(the controller's model, the record of its values for the log, or None when it is ``P``).

    Raises ParameterError (one line) for a bad spec or seed, or a drawn value out of range."""
    seed = dd.seed_value("mismatch.seed", cfg.seed)
    scaling = choice("mismatch.inertia_scaling", cfg.inertia_scaling, R.INERTIA_SCALING)
    specs = {}
    for name, (pname, _, modes, strict) in FIELDS.items():
        base = np.asarray(getattr(P, pname), dtype=float)
        floor = None if strict is None else -float(base.min()) if base.ndim < 2 else None
        specs[name] = dd.parse(f"mismatch.{name}", getattr(cfg, name), modes, floor, bool(strict))
    if all(s is None for s in specs.values()):
        return P, None
    n = P.n
    values: dict[str, Any] = {}
    for name, (pname, key, _, strict) in FIELDS.items():
        s, field = specs[name], f"mismatch.{name}"
        if pname == "J0":
            J0 = np.asarray(P.J0).reshape(3, 3)
            shape = (3,) if scaling == INDEPENDENT else (1,)
            f = dd.realise(field, s, 1.0, shape, seed, key)
            values["J0"] = _scaled_inertia(J0, np.broadcast_to(f, (3,)))
        elif pname == "J":
            shape = (n, 3) if scaling == INDEPENDENT else (n, 1)
            f = dd.realise(field, s, 1.0, shape, seed, key)
            values["J"] = np.stack([_scaled_inertia(P.J[i], np.broadcast_to(f[i], (3,))) for i in range(n)])
        else:
            base = getattr(P, pname)
            shape = np.shape(base)
            v = dd.realise(field, s, base, shape, seed, key, strict)
            values[pname] = float(v) if shape == () else v
    PC = with_model(P, "mismatch", **values)
    return PC, model_record(PC, seed)


def model_record(PC: PlantParams, seed: int) -> dict[str, Any]:
    """The controller's model values as plain lists (the log's ``controller_model`` attribute)."""
    return {
        "seed": seed,
        "payload_mass": PC.m0,
        "payload_inertia": np.asarray(PC.J0).reshape(3, 3).tolist(),
        "quad_masses": np.asarray(PC.m).tolist(),
        "quad_inertias": np.asarray(PC.J).tolist(),
        "attachment_points": np.asarray(PC.rho).tolist(),
        "cable_length": PC.l0,
        "cable_stiffness": PC.k,
        "cable_damping": PC.c,
        "torque_coefficient": PC.c_tau,
        "rotor_time_constant": PC.tau_m,
    }
