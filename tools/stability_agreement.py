"""The agreement table of docs/REPRODUCTION.md "Why: the linearised loop": for parameter points
across the tau_f, k_b/k_wb and T boundaries, the linear verdict (spectral radius of the period
map at hover and at the steady acceleration, or of the lap map) against the simulated verdict
(a full run, with and without the disturbances). Prints a Markdown table.

    .venv/bin/python tools/stability_agreement.py [--quick]
"""

from __future__ import annotations

import sys

import cable_yaw as cy
from cable_yaw.params import ParameterError

TAU_F = [0.01, 0.015, 0.02, 0.03, 0.05, 0.07, 0.1]
GAINS = [(4.0, 0.1), (4.0, 0.2), (4.0, 0.3), (4.0, 0.5), (2.5, 0.3), (2.5, 0.5), (1.5, 0.3), (4.0, 0.8)]
PERIODS = [10.0, 11.0, 11.5, 12.0, 13.0, 14.0, 20.0]


def simulated(overrides: list[str]) -> str:
    r = cy.simulate(cy.compose(overrides))
    return "ok" if r.status == "completed" else f"div. {r.status_time:.1f}"


def linear(overrides: list[str], at: str) -> str:
    try:
        lin = cy.linearise(cy.compose(overrides), at=at, check=False)
    except ParameterError as exc:
        return "no point" if "diverged" in str(exc) else str(exc)
    m = lin.modes[0]
    tag = "stable" if lin.spectral_radius < 1 else f"UNSTABLE ({m['growth_rate_per_s']:+.2f}/s)"
    return f"{lin.spectral_radius:.5f} {tag}"


def main(quick: bool = False) -> None:
    rows = []
    for tf in TAU_F[:2] if quick else TAU_F:
        ov = [f"controller.tau_f={tf}"]
        rows.append((f"tau_f = {tf}", linear(ov, "hover"), linear(ov, "accel"), simulated(ov),
                     simulated(ov + ["disturbance=none"])))  # fmt: skip
    for kb, kwb in GAINS[:2] if quick else GAINS:
        ov = [f"gains.kb={kb}", f"gains.kwb={kwb}"]
        rows.append((f"k_b = {kb}, k_wb = {kwb}", linear(ov, "hover"), linear(ov, "accel"), simulated(ov),
                     simulated(ov + ["disturbance=none"])))  # fmt: skip
    for T in PERIODS[:2] if quick else PERIODS:
        ov = ["traj=fast", f"traj.period={T}"]
        rows.append(
            (
                f"T = {T} s (lap map)",
                linear(ov, "lap"),
                "",
                simulated(ov),
                simulated(ov + ["disturbance=none"]),
            )
        )
    print("| point | linear: hover (or lap) | linear: accel | simulated | simulated, no disturbances |")
    print("|---|---|---|---|---|")
    for r in rows:
        print("| " + " | ".join(r) + " |")


if __name__ == "__main__":
    main("--quick" in sys.argv[1:])
