"""Output of a linearisation: the rich table of the least stable modes, ``stability.json`` and
``eigenvalues.png`` (the discrete eigenvalues in the unit disc), and a sweep's plot."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from rich.table import Table

from cable_yaw.analysis.report import make_console
from cable_yaw.io.atomic import write_json_atomic
from cable_yaw.stability.modes import participation_text
from cable_yaw.stability.operating_points import Linearisation


def print_modes(lin: Linearisation, count: int = 8) -> None:
    """The ``count`` least stable modes as a rich table, with the spectral radius."""
    info = lin.point.info
    title = (f"{lin.at}: spectral radius {lin.spectral_radius:.8f} over {lin.point.dt:g} s "
             f"({'stable' if lin.spectral_radius < 1 else 'UNSTABLE'}; "
             f"{info.get('neutral_directions', 0)} neutral estimator directions left out; "
             f"saturated {100 * info.get('saturated_fraction', 0.0):.1f} %)")  # fmt: skip
    t = Table(title=title)
    for c in ("#", "|lambda|", "growth [1/s]", "freq [Hz]", "participation"):
        t.add_column(c, justify="left" if c == "participation" else "right")
    for k, m in enumerate(lin.modes[:count]):
        g = m["growth_rate_per_s"]
        t.add_row(str(k + 1), f"{m['modulus']:.8f}", "-inf" if g is None else f"{g:+.5f}",
                  f"{m['frequency_hz']:.4f}", participation_text(m["participation"]))  # fmt: skip
    make_console().print(t)


def eigenvalue_figure(groups: list[tuple[np.ndarray, str]], colours: np.ndarray | None = None,
                      title: str = "") -> Figure:  # fmt: skip
    """Discrete eigenvalues in the unit disc; ``groups`` of (eigenvalues, label); with
    ``colours`` (one value per group) they are coloured by it (a sweep's parameter)."""
    fig = Figure(figsize=(6, 6))
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    th = np.linspace(0, 2 * np.pi, 400)
    ax.plot(np.cos(th), np.sin(th), "k-", lw=0.8)
    sc = None
    for k, (lam, label) in enumerate(groups):
        if colours is None:
            ax.plot(lam.real, lam.imag, "x", label=label)
        else:
            sc = ax.scatter(lam.real, lam.imag, c=np.full(len(lam), colours[k]), s=10,
                            vmin=colours.min(), vmax=colours.max(), cmap="viridis")  # fmt: skip
    if sc is not None:
        fig.colorbar(sc, ax=ax, label=title)
    elif groups:
        ax.legend(loc="lower left")
    ax.set_aspect("equal")
    ax.set_xlabel("Re lambda")
    ax.set_ylabel("Im lambda")
    ax.set_title(title if colours is None else "eigenvalues of the period map")
    return fig


def write_outputs(lin: Linearisation, out: Path) -> tuple[Path, Path]:
    """``stability.json`` and ``eigenvalues.png`` in ``out`` (created)."""
    out.mkdir(parents=True, exist_ok=True)
    js = write_json_atomic(out / "stability.json", lin.to_dict())
    fig = eigenvalue_figure(
        [(lin.spectrum.eigenvalues, lin.at)], title=f"{lin.at}: rho = {lin.spectral_radius:.6f}"
    )
    png = out / "eigenvalues.png"
    fig.savefig(png, dpi=120)
    return js, png
