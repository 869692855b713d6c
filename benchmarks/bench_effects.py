"""The closed loop's cost per plant step with each effect of issue 12 on, and with all on
(``docs/MODEL.md`` §17-§19), against the default loop: CPU µs per plant step over the steps a
short slow-path run simulates (a run that diverges is timed over the steps it did), best of
``--repeats``, every kernel compiled before timing::

    python benchmarks/bench_effects.py [--repeats 3] [--t-end 20]
"""

from __future__ import annotations

import argparse
import time

from cable_yaw import compose
from cable_yaw.scenario.reference import build_reference_table
from cable_yaw.sim.closed_loop import run_chunk
from cable_yaw.sim.runner import initial_state, prepare, run_data, run_model

WIND = ["wind=light", "wind.mean=[0,0,0]", "wind.w20=2.0"]  # weak turbulence: the run survives it
CASES = [
    ("every effect off (default)", []),
    ("command + sensing delays (delay=wifi_10ms)", ["delay=wifi_10ms"]),
    ("sensing errors (sensing=mocap_imu)", ["sensing=mocap_imu"]),
    ("model mismatch (mismatch=example)", ["mismatch=example"]),
    ("true rotors + thrust noise (actuators=example)", ["actuators=example"]),
    ("wind drag + Dryden turbulence, W20 = 2 m/s", WIND),
    ("downwash (downwash=momentum)", ["downwash=momentum"]),
    ("all of the above", ["delay=wifi_10ms", "sensing=mocap_imu", "mismatch=example",
                          "actuators=example", *WIND, "downwash=momentum"]),
]  # fmt: skip


def us_per_step(overrides: list[str], t_end: float, repeats: int) -> tuple[float, int]:
    """(best CPU µs per plant step, steps timed) of the loop alone."""
    best, steps = float("inf"), 0
    for r in range(repeats + 1):  # the first one compiles
        pp = prepare(compose(["traj=slow", f"sim.t_end={t_end}", *overrides]))
        ref = build_reference_table(pp.TP, pp.S.h, pp.C.coop_every, pp.n_steps)
        M, D = run_model(pp, ref), run_data(pp, initial_state(pp), pp.n_steps)
        t0 = time.process_time()
        s, _, _, _ = run_chunk(0, pp.n_steps, 0, M, D)
        dt = time.process_time() - t0
        if r > 0 and dt / s < best:
            best, steps = dt / s, s
    return best * 1e6, steps


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--t-end", type=float, default=20.0, help="simulated s after the yaw switch")
    args = ap.parse_args(argv)
    base = None
    print(f"CPU µs per plant step, slow path, sim.t_end={args.t_end}, best of {args.repeats}")
    for name, ov in CASES:
        us, steps = us_per_step(ov, args.t_end, args.repeats)
        base = us if base is None else base
        print(f"  {us:6.3f} µs/step  x{us / base:5.2f}  ({steps} steps)  {name}", flush=True)


if __name__ == "__main__":
    main()
