"""Linearisation timings (``make bench``, issue 11): the hover Jacobian (settling, Newton's
check of the fixed point, the Jacobian with the second step size: what `cable-yaw stability`
does) and one lap map of the slow figure-eight (2000 cooperative periods, one step size).
Wall and CPU (user + sys of this process) seconds; the machine is shared, so CPU time is the
figure to compare; limits 10 s and 60 s wall. Compilation is excluded (a warm-up call first).
"""

from __future__ import annotations

import os
import time

from rich.console import Console
from rich.table import Table

LIMITS = {"hover Jacobian": 10.0, "lap map (slow, T = 20 s)": 60.0}


def timed(fn) -> tuple[float, float]:
    t, c = time.perf_counter(), os.times()
    fn()
    c2 = os.times()
    return time.perf_counter() - t, (c2.user - c.user) + (c2.system - c.system)


def main() -> None:
    import cable_yaw as cy

    cfg = cy.compose([])
    cy.linearise(cfg, at="hover", check=False, settle_s=0.1)  # compile / load the kernels
    rows = [
        ("hover Jacobian", timed(lambda: cy.linearise(cfg, at="hover"))),
        ("lap map (slow, T = 20 s)", timed(lambda: cy.linearise(cfg, at="lap"))),
    ]
    t = Table(title="cable-yaw stability")
    for c in ("what", "wall (s)", "CPU (s)", "limit (s)", "ok"):
        t.add_column(c)
    for name, (wall, cpu) in rows:
        t.add_row(
            name, f"{wall:.2f}", f"{cpu:.2f}", f"{LIMITS[name]:g}", "yes" if wall <= LIMITS[name] else "NO"
        )
    Console().print(t)


if __name__ == "__main__":
    main()
