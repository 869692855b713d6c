"""The compiled-code cache: a cold and a warm process give the same bits, and an edit to any
kernel source recompiles its callers (cable_yaw/_jit.py)."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import cable_yaw
from cable_yaw import _jit

PACKAGE = Path(cable_yaw.__file__).resolve().parent

# A short run in the configuration that exposed the defect (the full parallel disturbance term
# and the times-m0 estimator scaling: the loop is sensitive enough to amplify one changed
# rounding into a different trajectory); it diverges about 8 s in, after the disturbances start.
DIGEST = """
import hashlib, json, numpy as np, cable_yaw
r = cable_yaw.simulate(cable_yaw.compose([
    "controller.parallel_disturbance=full", "controller.estimator_x0_scaling=times_m0", "sim.t_end=1"]))
out = {k: hashlib.sha256(np.ascontiguousarray(v).tobytes()).hexdigest() for k, v in r.datasets.items()}
out["status"] = [r.status, r.status_time]
print(json.dumps(out))
"""


def _run(code: str, env: dict[str, str], cwd: Path | None = None) -> str:
    p = subprocess.run(
        [sys.executable, "-c", code], env=env, cwd=cwd, capture_output=True, text=True, timeout=600
    )
    assert p.returncode == 0, p.stderr[-2000:]
    return p.stdout.strip().splitlines()[-1]


def _env(**extra: str) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if not k.startswith("NUMBA_")}
    env.update(extra)
    return env


@pytest.mark.slow
def test_cold_and_warm_processes_give_identical_bits(tmp_path):
    """A process that compiles every kernel (empty private cache) and one that loads them all
    from that cache write the same log, bit for bit. Before the kernels were self-contained the
    cold process bound the closed loop to the standalone cooperative_update (compiled there
    first) and the warm one to the loop's own copy, which fuses multiply-adds differently: the
    payload moment differed from t = 5.04 s on."""
    env = _env(NUMBA_CACHE_DIR=str(tmp_path / "numba"))
    cold = json.loads(_run(DIGEST, env))
    assert any((tmp_path / "numba").rglob("*.nbi")), "the cold process wrote no cache"
    warm = json.loads(_run(DIGEST, env))
    assert cold["status"][0] == "diverged"  # the run reached the sensitive part (t > 5 s)
    assert cold == warm


CALLER = """
import json, cable_yaw
from cable_yaw.plant.dynamics import attachment_acceleration
assert cable_yaw.__file__.startswith({root!r}), cable_yaw.__file__
a = attachment_acceleration((0.0, 0.0, 0.0), (1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0),
                            (0.0, 0.0, 0.0), (0.0, 0.0, 1.0), (1.0, 0.0, 0.0))
print(json.dumps([list(a), attachment_acceleration.stats.cache_hits.most_common(1)[0][1]
                  if attachment_acceleration.stats.cache_hits else 0]))
"""


def test_an_edit_to_a_helper_recompiles_its_callers(tmp_path):
    """attachment_acceleration (plant/dynamics.py) inlines geometry.cross; numba alone stamps
    its cache with dynamics.py only, so after an edit to cross it would load the old code.
    Here the stamp holds the hash of every kernel source: the edit is seen at once, and the
    recompiled code is cached again."""
    root = tmp_path / "src"
    shutil.copytree(PACKAGE, root / "cable_yaw", ignore=shutil.ignore_patterns("__pycache__"))
    env = _env(PYTHONPATH=str(root), NUMBA_CACHE_DIR=str(tmp_path / "numba"))
    code = CALLER.format(root=str(root))
    # a = R0 (Wdot0 x rho) = e3 x e1 = e2 for zero acc0 and W0
    assert json.loads(_run(code, env, cwd=tmp_path)) == [[0.0, 1.0, 0.0], 0]  # compiled
    assert json.loads(_run(code, env, cwd=tmp_path)) == [[0.0, 1.0, 0.0], 1]  # loaded from the cache

    geometry = root / "cable_yaw" / "geometry.py"
    old = "return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])"
    text = geometry.read_text()
    assert text.count(old) == 1
    geometry.write_text(
        text.replace(old, "return (a[1] * b[2] - a[2] * b[1], 2.0 * (a[2] * b[0] - a[0] * b[2]), 0.0)")
    )
    assert json.loads(_run(code, env, cwd=tmp_path)) == [[0.0, 2.0, 0.0], 0]  # recompiled: new cross
    assert json.loads(_run(code, env, cwd=tmp_path)) == [[0.0, 2.0, 0.0], 1]  # and cached again


def test_kernel_sources_cover_every_compiled_module_and_what_it_imports():
    """The hashed set holds every module that defines kernels and the modules whose constants
    they read (control/params.py: the option ids; config.py: the choice lists), not the front
    end (an edit to the CLI or the plots does not recompile anything)."""
    files = {f.relative_to(PACKAGE).as_posix() for f in _jit.kernel_sources()}
    defining = {
        f.relative_to(PACKAGE).as_posix()
        for f in PACKAGE.rglob("*.py")
        if "cable_yaw._jit import" in f.read_text() and "__pycache__" not in f.parts
    }
    assert defining <= files
    assert {"_jit.py", "geometry.py", "control/params.py", "plant/state.py", "config.py"} <= files
    assert not files & {
        "cli/__init__.py",
        "cli/app.py",
        "cli/commands.py",
        "analysis/plots.py",
        "analysis/metrics.py",
        "sim/runner.py",
        "__init__.py",
    }
    # the log schema is hashed exactly when a kernel module imports it (the log buffers' shapes)
    importers = [f for f in defining if "from cable_yaw.io.schema import" in (PACKAGE / f).read_text()]
    assert ("io/schema.py" in files) == bool(importers)
    assert len(_jit.KERNEL_SOURCES_HASH) == 64


def test_the_hash_holds_the_generated_dispatch_and_not_the_caches():
    """The generated controller dispatch (control/dispatch.py) is part of the kernel hash; files
    under __pycache__ (where that dispatch may be written) are not sources."""
    from cable_yaw.registry import dispatch_source

    sources = _jit.kernel_sources()
    assert not [f for f in sources if "__pycache__" in f.parts]
    assert (PACKAGE / "control" / "dispatch.py") in sources
    assert _jit.KERNEL_SOURCES_HASH == _jit._hash_sources(sources, (dispatch_source(),))
    assert _jit.KERNEL_SOURCES_HASH != _jit._hash_sources(sources, (dispatch_source() + "#",))
    assert _jit.KERNEL_SOURCES_HASH != _jit._hash_sources(sources)


def test_constant_int_arguments_compile_one_plain_specialisation():
    """A kernel called from compiled code with several constant ints is compiled once, for int64
    (not once per constant); one that needs the constant (a heterogeneous tuple's index) still
    gets its literal specialisation."""
    from numba.core import types

    jit = _jit._decorator(_nrt=False)  # the project's dispatcher, without the cache (fresh signatures)

    @jit
    def pick(a, i):
        return a[i] + i

    @jit
    def field(t, i):
        return t[i]

    @jit
    def caller(a, t):
        return pick(a, 0) + pick(a, 1) + pick(a, 2) + field(t, 0) + field(t, 1)

    import numpy as np

    assert caller(np.array([1.0, 2.0, 3.0]), (4.0, 5)) == 1.0 + 3.0 + 5.0 + 4.0 + 5.0
    assert [tuple(s.args) for s in pick.nopython_signatures] == [(types.float64[::1], types.int64)]
    assert {s.args[1] for s in field.nopython_signatures} == {types.literal(0), types.literal(1)}


def test_consecutive_and_parenthesised_imports_are_all_followed():
    """Each line of a block of ``from cable_yaw... import`` lines feeds the hash (a plain name list
    ends with its line; a parenthesised one may span lines and hold comments)."""
    text = (
        "from cable_yaw._jit import jit\n"
        "from cable_yaw.control.dispatch import load_dispatch\n"
        "from cable_yaw.geometry import (  # the math\n    add,\n    sub,  # two\n)\n"
        "from cable_yaw.plant.state import quad_base\n"
        "import cable_yaw.registry\n"
    )
    names = {f.relative_to(PACKAGE).as_posix() for f in _jit._imported_files(text)}
    assert names == {"_jit.py", "control/dispatch.py", "geometry.py", "plant/state.py", "registry.py"}
