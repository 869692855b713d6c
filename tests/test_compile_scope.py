"""A run compiles only the code it executes (docs/EXTENDING.md, "What a run compiles").

The effects that are off by default (delays and sensing errors, wind and downwash, the projected
RK4 integrator) are types the kernels branch on at compile time, so a default run types, lowers
and links none of their code: the cold compile of the default run does not grow with them. In a
fresh process (the compiled code comes from the shared cache, so this costs seconds), a default
run must leave those kernels without a single compiled signature, and a run that uses them must
compile (or load) them.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

PROBE = """
import json, sys
from cable_yaw import compose, simulate
from cable_yaw.sim import closed_loop
simulate(compose(sys.argv[1:]))
out = {}
for loop in (closed_loop._run_chunk_plain, closed_loop._run_chunk_effects):
    for cres in loop.overloads.values():  # compiled here or loaded from the cache
        module = cres.library._get_module_for_linking()  # the loop and every callee linked into it
        out[loop.__name__] = [f.name for f in module.functions if not f.is_declaration]
print(json.dumps(out))
"""
# fragments of the mangled names of the kernels of each effect (numba mangles module and name)
MARKS = {
    "aero": "5plant4aero",
    "rk4 projected": "18rk4_projected_step",
    "rkmk4": "10rkmk4_step",
    "effects": "3sim7effects",  # measure, log_effects
    "sensing": "3sim7sensing",
}


def _linked(*overrides: str) -> dict[str, set[str]]:
    """Which loop a short run of ``overrides`` used (fresh process), and which effects' kernels
    are linked into it: {loop name: {keys of MARKS present}}."""
    p = subprocess.run(
        [sys.executable, "-c", PROBE, "sim.t_end=0.02", *overrides],
        capture_output=True, text=True, check=True, env={**os.environ},
    )  # fmt: skip
    loops = json.loads(p.stdout.strip().splitlines()[-1])
    return {
        loop: {k for k, m in MARKS.items() if any(m in f for f in names)} for loop, names in loops.items()
    }


def test_a_default_run_links_none_of_the_effects():
    assert _linked() == {"_run_chunk_plain": {"rkmk4"}}


@pytest.mark.parametrize(
    "overrides, loop, linked",
    [
        (["wind=light", "wind.mean=[0,0,0]"], "_run_chunk_plain", {"aero", "rkmk4"}),
        (["downwash=momentum"], "_run_chunk_plain", {"aero", "rkmk4"}),
        (["delay=wifi_10ms"], "_run_chunk_effects", {"effects", "sensing", "rkmk4"}),
        (["sim.integrator.method=rk4_projected"], "_run_chunk_plain", {"rk4 projected"}),
    ],
)
def test_a_run_with_an_effect_links_its_code(overrides, loop, linked):
    assert _linked(*overrides) == {loop: linked}
