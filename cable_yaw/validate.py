"""Parameter validation: the one public API every parameter builder uses (plant, control,
scenario, sim). Each check either returns the validated value or raises :class:`ParameterError`
with one line naming the field, the value given and what is allowed."""

from __future__ import annotations

import math
from typing import Any


class ParameterError(ValueError):
    """An invalid parameter; the message is one line naming the field and the allowed range."""


def fail(field: str, value: Any, allowed: str) -> None:
    """Raise :class:`ParameterError` ``"field = value: allowed"``."""
    raise ParameterError(f"{field} = {value!r}: {allowed}")


def positive(field: str, value: Any, unit: str, allow_zero: bool = False) -> float:
    """``value`` as a finite float > 0 (>= 0 with ``allow_zero``); ``unit`` names its unit."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        fail(field, value, f"must be a number {'>= 0' if allow_zero else '> 0'} ({unit})")
    if not math.isfinite(v) or v < 0 or (v == 0 and not allow_zero):
        fail(field, value, f"must be a finite number {'>= 0' if allow_zero else '> 0'} ({unit})")
    return v


def choice(field: str, value: Any, allowed: Any) -> int:
    """The kernel id of ``value`` among ``allowed``: a :class:`~cable_yaw.registry.Registry`
    (its registered id) or a tuple of names (the index, the legacy form)."""
    from cable_yaw.registry import Registry

    if isinstance(allowed, Registry):
        return allowed.get(value, field).id
    value = getattr(value, "value", value)
    if value not in allowed:
        fail(field, value, f"must be one of {', '.join(allowed)}")
    return allowed.index(value)
