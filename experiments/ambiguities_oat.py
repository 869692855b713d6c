"""One-factor-at-a-time study of the readings of docs/MODEL.md §15: which variant reproduces which
of the paper's findings. Each variant changes one field from the default configuration; every
variant runs GC and DYGC on the slow path and on the fast path at T = 12 s (150 s after the yaw
switch). Runs are reused like the tables' (same folder rule).

    .venv/bin/python experiments/ambiguities_oat.py [--out outputs/ambiguities]

Writes ``ambiguities.md`` and ``ambiguities.csv``. (The full factorial of the main readings is
the Hydra experiment ``+experiment=ambiguities``.)
"""

from __future__ import annotations

import argparse
from pathlib import Path

import pandas as pd

from cable_yaw import compose
from cable_yaw.analysis.metrics import compute_metrics
from cable_yaw.io.atomic import write_text_atomic
from cable_yaw.io.runlog import load_run
from cable_yaw.runs.campaign import Job, run_campaign

VARIANTS: dict[str, list[str]] = {
    "default (working readings)": [],
    "allocation: per-rotor clip": ["controller.allocation=clip"],
    "yaw anti-windup: none": ["controller.yaw_antiwindup=none"],
    "clip + no anti-windup (literal)": ["controller.allocation=clip", "controller.yaw_antiwindup=none"],
    "k_Iy = 0.5 (no anti-windup)": ["gains.kIy=0.5", "controller.yaw_antiwindup=none"],
    "payload PD: moment (literal)": ["controller.payload_att_gains=moment"],
    "payload PD: per-axis": ["controller.payload_att_gains=per_axis"],
    "tau_f = 0.07 s": ["controller.tau_f=0.07"],
    "tau_f = 0.15 s": ["controller.tau_f=0.15"],
    "cable FF: D-rot": ["controller.cable_ff=rot"],
    "attitude FF: zero": ["controller.att_ff=zero"],
    "a_i: plant accelerations": ["controller.accel_source=oracle"],
    "full Delta_xi in (26), (28)": ["controller.parallel_disturbance=full"],
    "h_x0 * m0 in (43)": ["controller.estimator_x0_scaling=times_m0"],
    "GC integral weight diag(1,1,3)": ["controller.gc_integral_weight=separated"],
    "attitude layer 100 Hz (literal)": ["sim.attitude_hz=100"],
    "plant: paper rigid-coupled": ["plant=paper_rigid_coupled"],
    "unilateral cables": ["plant.cable_unilateral=true"],
    "literal preparatory phase": ["traj.prep=literal"],
    "heading from desired positions": ["heading.viewpoint_from=desired"],
    "zig-zag attachment (+,-,+,-)": [
        "plant.attachment_points=[[0.1,-0.9,-0.1],[-0.1,-0.3,-0.1],[0.1,0.3,-0.1],[-0.1,0.9,-0.1]]"
    ],
    "quad yaw disturbance sign -": ["disturbance.sign_quad_moment=[1,1,-1]"],
    "no disturbances": ["disturbance=none"],
}
SCENARIOS = {"slow": ["traj=slow"], "T12": ["traj=fast_feasible"]}


def slug(text: str) -> str:
    return "".join(c if c.isalnum() else "_" for c in text).strip("_")[:40]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="outputs/ambiguities")
    out = Path(ap.parse_args().out)
    jobs = []
    for k, (variant, ov) in enumerate(VARIANTS.items()):
        for scen, so in SCENARIOS.items():
            for c in ("gc", "dygc"):
                o = [f"controller={c}", *so, *ov]
                jobs.append(Job(f"v{k:02d}_{slug(variant)}_{scen}_{c}", compose(o), o))
    results = run_campaign(jobs, out / "runs", lambda name, i, n: print(f"[{i}/{n}] {name}", flush=True))
    rows = []
    for k, variant in enumerate(VARIANTS):
        for scen in SCENARIOS:
            row = {"variant": variant, "scenario": scen}
            for c in ("gc", "dygc"):
                log = load_run(results[f"v{k:02d}_{slug(variant)}_{scen}_{c}"].path)
                m = compute_metrics(log)
                st = m["status"] if m["status"] == "completed" else f"div. {m['status_time']:.1f}"
                row[f"{c}_status"] = st
                ok = m["status"] == "completed"
                row[f"{c}_z"] = m["payload_position_rmse"][2] if ok else None
                row[f"{c}_tilt23"] = (sum(m["quadrotor_tilt_rmse_deg"][1:3]) / 2) if ok else None
                row[f"{c}_head23"] = (sum(m["quadrotor_heading_rmse_deg"][1:3]) / 2) if ok else None
                g = m["quadrotor_tilt_growth_deg_per_100s"][1:3]
                row[f"{c}_growth23"] = (sum(g) / 2) if ok and None not in g else None
            rows.append(row)
    df = pd.DataFrame(rows)
    out.mkdir(parents=True, exist_ok=True)
    write_text_atomic(out / "ambiguities.csv", df.to_csv(index=False))

    def f(v, d=2):
        return "—" if v is None or v != v else f"{v:.{d}f}"

    def cut(g, d):
        return "—" if g is None or d is None or g != g or d != d or g == 0 else f"{(g - d) / g * 100:.0f}"

    lines = [
        "| variant | scen. | GC | DYGC | Z GC / DYGC [m] | Z cut % | Q2/Q3 tilt GC / DYGC [deg] | tilt cut % "
        "| Q2/Q3 heading GC / DYGC [deg] | Q2/Q3 tilt growth GC / DYGC [deg/100 s] |",
        "|---|---|---|---|---|---:|---|---:|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['variant']} | {r['scenario']} | {r['gc_status']} | {r['dygc_status']} | "
            f"{f(r['gc_z'], 3)} / {f(r['dygc_z'], 3)} | {cut(r['gc_z'], r['dygc_z'])} | "
            f"{f(r['gc_tilt23'])} / {f(r['dygc_tilt23'])} | {cut(r['gc_tilt23'], r['dygc_tilt23'])} | "
            f"{f(r['gc_head23'], 1)} / {f(r['dygc_head23'], 1)} | "
            f"{f(r['gc_growth23'])} / {f(r['dygc_growth23'])} |"
        )
    write_text_atomic(out / "ambiguities.md", "\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
