"""``cable-yaw stability sweep KEY=a:b:n``: the spectral radius against one parameter
(``docs/STABILITY.md`` §5).

n values from a to b (linear), one linearisation each at the chosen operating point; where
rho - 1 changes sign between neighbours the crossing is located by bisection (hover, accel:
``BISECTIONS`` more linearisations) or, for the lap map, by linear interpolation of rho.
A point whose operating point cannot be settled (the loop diverges) is kept with its reason.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from cable_yaw.io.atomic import write_json_atomic
from cable_yaw.params import ParameterError
from cable_yaw.stability.modes import participation_text
from cable_yaw.stability.operating_points import Linearisation
from cable_yaw.stability.report import eigenvalue_figure

BISECTIONS = 6
MAX_POINTS = 200


def parse_range(spec: str) -> tuple[str, np.ndarray]:
    """``KEY=a:b:n`` -> (KEY, n values from a to b). Raises ParameterError (one line)."""
    key, eq, rng = spec.partition("=")
    parts = rng.split(":")
    allowed = "must be KEY=a:b:n (numbers a, b; an integer 2 <= n <= 200)"
    if not eq or not key or len(parts) != 3:
        raise ParameterError(f"stability sweep: {spec!r}: {allowed}")
    try:
        a, b, n = float(parts[0]), float(parts[1]), int(parts[2])
    except ValueError:
        raise ParameterError(f"stability sweep: {spec!r}: {allowed}") from None
    if not (math.isfinite(a) and math.isfinite(b)) or not 2 <= n <= MAX_POINTS:
        raise ParameterError(f"stability sweep: {spec!r}: {allowed}")
    return key, np.linspace(a, b, n)


def _point(value: float, lin: Linearisation | None, why: str = "") -> dict[str, Any]:
    if lin is None:
        return {"value": value, "spectral_radius": None, "reason": why}
    m = lin.modes[0]
    return {"value": value, "spectral_radius": lin.spectral_radius,
            "growth_rate_per_s": m["growth_rate_per_s"], "frequency_hz": m["frequency_hz"],
            "least_stable_mode": participation_text(m["participation"]),
            "eigenvalues": [[float(v.real), float(v.imag)] for v in lin.spectrum.eigenvalues]}  # fmt: skip


def sweep(
    key: str, values: np.ndarray, at: str, linearise_at: Callable[[float], Linearisation]
) -> dict[str, Any]:
    """Linearise at every value (``linearise_at(value)``), locate the crossings of rho = 1."""
    points = []
    for v in values:
        try:
            points.append(_point(float(v), linearise_at(float(v))))
        except ParameterError as exc:  # the operating point could not be settled
            points.append(_point(float(v), None, str(exc)))
    crossings = []
    for p, q in zip(points, points[1:], strict=False):
        rp, rq = p["spectral_radius"], q["spectral_radius"]
        if rp is None or rq is None or (rp < 1.0) == (rq < 1.0):
            continue
        lo, hi, rlo, rhi = p["value"], q["value"], rp, rq
        if at != "lap":
            for _ in range(BISECTIONS):
                mid = 0.5 * (lo + hi)
                try:
                    rm = linearise_at(mid).spectral_radius
                except ParameterError:
                    break
                if (rm < 1.0) == (rlo < 1.0):
                    lo, rlo = mid, rm
                else:
                    hi, rhi = mid, rm
        x = lo + (1.0 - rlo) * (hi - lo) / (rhi - rlo)  # linear interpolation in the last bracket
        crossings.append({"value": x, "bracket": [lo, hi], "stable_side": "below" if rlo < 1.0 else "above"})
    return {"key": key, "operating_point": at, "points": points, "crossings": crossings}


def write_sweep(result: dict[str, Any], out: Path) -> list[Path]:
    """``stability.json``, ``spectral_radius.png`` and ``eigenvalues.png`` (coloured by the value)."""
    out.mkdir(parents=True, exist_ok=True)
    paths = [write_json_atomic(out / "stability.json", result)]
    ok = [p for p in result["points"] if p["spectral_radius"] is not None]
    fig = Figure(figsize=(7, 4))
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    ax.plot([p["value"] for p in ok], [p["spectral_radius"] for p in ok], "o-")
    ax.axhline(1.0, color="k", lw=0.8)
    for c in result["crossings"]:
        ax.axvline(c["value"], color="r", ls="--", lw=0.8)
    ax.set_xlabel(result["key"])
    ax.set_ylabel("spectral radius")
    ax.set_title(
        f"{result['operating_point']}: crossings {[round(c['value'], 6) for c in result['crossings']]}"
    )
    fig.tight_layout()
    fig.savefig(out / "spectral_radius.png", dpi=120)
    paths.append(out / "spectral_radius.png")
    groups = [(np.array([complex(*e) for e in p["eigenvalues"]]), "") for p in ok]
    if groups:
        fig = eigenvalue_figure(groups, np.array([p["value"] for p in ok]), title=result["key"])
        fig.savefig(out / "eigenvalues.png", dpi=120)
        paths.append(out / "eigenvalues.png")
    return paths
