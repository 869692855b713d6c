"""The viewpoint study (issue 13): GC and DYGC on the slow path with the viewpoints moved.

The paper places V2, V3 ("inner viewpoints", tracked by Q2/Q3) and V1, V4 ("outer viewpoints") at the
quadrotors' altitude; its Figure 5 (their positions) is not in the text. Our default (Q19) is
V = (-6, 0), (0, 2), (0, -2), (6, 0): the inner ones at the lobe centres of the figure-eight
x = 3 sin(2 w t), y = 4 cos(w t) (the lobes span y in [0, 4] and [-4, 0]; each centre is 2 m from the
path's far end, from the crossing and 2.6 m from the lobe's sides). Placements tried (V3 the mirror of
V2 in y, V1 of V4 in x, as the path's half-period symmetry pairs them, docs/MODEL.md Q27):

* inner toward the lobe's far end: V2 = (0, 2 + 2 s), s = 0.25, 0.5, 0.75, 0.9
* inner toward the crossing:       V2 = (0, 2 - 2 s), s = 0.25, 0.5, 0.75
* inner toward the lobe's side:    V2 = (2.6 s, 2),   s = 0.25, 0.5, 0.75, 0.9
* outer toward and away:           V4 = (r, 0),       r = 3.5, 4.5, 9, 12 (default 6)

For each placement and controller: heading RMSE (Q2/Q3), tilt RMSE (Q2/Q3) and its growth (envelope
slope, deg per 100 s), payload Z RMSE, status. Writes outputs/viewpoints/viewpoints.{md,csv} and the
figure placements.png (the placements over the path). Runs are reused (runs/campaign.py):

    .venv/bin/python experiments/viewpoints.py [--out DIR] [EXTRA_OVERRIDES ...]
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np
import pandas as pd

LOBE_SIDE = 1.5 * 2.0 * math.sqrt(1.0 - 2.0**2 / 16.0)  # the path's |x| at y = 2 (the lobe centre's level), m


def placements() -> dict[str, tuple[str, list[list[float]]]]:
    """name -> (family, V (4, 2) inertial x, y m)."""

    def vp(inner: tuple[float, float], r: float = 6.0) -> list[list[float]]:
        x, y = inner
        return [[-r, 0.0], [x, y], [x, -y], [r, 0.0]]

    out = {"default": ("default", vp((0.0, 2.0)))}
    for s in (0.25, 0.5, 0.75, 0.9):
        out[f"inner_far_{s:g}"] = ("inner toward the far end", vp((0.0, round(2.0 + 2.0 * s, 6))))
    for s in (0.25, 0.5, 0.75):
        out[f"inner_cross_{s:g}"] = ("inner toward the crossing", vp((0.0, round(2.0 - 2.0 * s, 6))))
    for s in (0.25, 0.5, 0.75, 0.9):
        out[f"inner_side_{s:g}"] = ("inner toward the side", vp((round(LOBE_SIDE * s, 6), 2.0)))
    for r in (3.5, 4.5, 9.0, 12.0):
        out[f"outer_{r:g}"] = ("outer", vp((0.0, 2.0), r))
    return out


def _row(name: str, family: str, ctrl: str, V: list, metrics: dict) -> dict:
    def worst(key: str) -> float | None:
        vals = [metrics.get(key, [None] * 4)[i] for i in (1, 2)]
        return None if any(v is None for v in vals) else max(vals)

    return {
        "placement": name, "family": family, "controller": ctrl, "V2": f"({V[1][0]:g}, {V[1][1]:g})",
        "V4": f"({V[3][0]:g}, {V[3][1]:g})", "status": metrics["status"], "t_end": metrics["status_time"],
        "heading_Q2": metrics["quadrotor_heading_rmse_deg"][1],
        "heading_Q3": metrics["quadrotor_heading_rmse_deg"][2],
        "tilt_Q2": metrics["quadrotor_tilt_rmse_deg"][1], "tilt_Q3": metrics["quadrotor_tilt_rmse_deg"][2],
        "tilt_growth_Q23": worst("quadrotor_tilt_growth_deg_per_100s"),
        "payload_z_rmse": metrics["payload_position_rmse"][2],
    }  # fmt: skip


def plot_placements(places: dict, out: Path) -> list[Path]:
    """The figure-eight (56) and every placement tried (one marker style per family)."""
    from cable_yaw.analysis.plots import new_figure, save_figure

    fig = new_figure((8.0, 4.6))
    ax = fig.add_subplot(1, 1, 1)
    t = np.linspace(0.0, 2.0 * math.pi, 400)
    ax.plot(3.0 * np.sin(2.0 * t), 4.0 * np.cos(t), color="0.5", lw=1.0, label="payload path (56)")
    styles = {"default": ("k", "X", 90), "inner toward the far end": ("tab:blue", "^", 30),
              "inner toward the crossing": ("tab:green", "v", 30),
              "inner toward the side": ("tab:orange", ">", 30),
              "outer": ("tab:red", "o", 30)}  # fmt: skip
    seen = set()
    for family, V in places.values():
        color, marker, size = styles[family]
        pts = np.array(V)
        if family == "outer":
            pts = pts[[0, 3]]
        elif family != "default":
            pts = pts[[1, 2]]
        ax.scatter(pts[:, 0], pts[:, 1], color=color, marker=marker, s=size,
                   label=None if family in seen else family)  # fmt: skip
        seen.add(family)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title("Viewpoint placements tried (V2/V3 inner, V1/V4 outer)", fontsize=9)
    ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.15), ncol=3)
    return save_figure(fig, out / "placements", formats=("png", "pdf"))


def main() -> int:
    from cable_yaw.analysis.sweeps import to_markdown
    from cable_yaw.cli.app import compose
    from cable_yaw.io.atomic import write_text_atomic
    from cable_yaw.runs.campaign import Job, run_campaign

    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", default="outputs/viewpoints")
    ap.add_argument("extra", nargs="*", help="overrides for every run (e.g. traj=fast_feasible)")
    args = ap.parse_args()
    out = Path(args.out)
    places = placements()
    jobs = []
    for name, (_, V) in places.items():
        for ctrl in ("gc", "dygc"):
            vp = "[" + ",".join(f"[{x:g},{y:g}]" for x, y in V) + "]"
            ov = [
                f"controller={ctrl}",
                "traj=slow",
                f"heading.viewpoints={vp}",
                "sim.log=summary",
                *args.extra,
            ]
            jobs.append(Job(f"{name}_{ctrl}", compose(ov), ov))
    results = run_campaign(jobs, out / "runs", progress=lambda n, k, m: print(f"[{k}/{m}] {n}", flush=True))
    import json

    rows = []
    for name, (family, V) in places.items():
        for ctrl in ("gc", "dygc"):
            r = results[f"{name}_{ctrl}"]
            rows.append(_row(name, family, ctrl, V, json.loads((r.path.parent / "metrics.json").read_text())))
    df = pd.DataFrame(rows)
    write_text_atomic(out / "viewpoints.csv", df.to_csv(index=False))
    write_text_atomic(out / "viewpoints.md", to_markdown(df, float_digits=3))
    for p in plot_placements(places, out):
        print(p)
    print(out / "viewpoints.md")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
