"""The attitude layer's controller dispatch, generated from the registered controllers.

numba compiles every call statically, so the choice of controller at run time (``C.controller``,
a kernel id) has to be source code with one branch per controller. That source is generated
here: every registered controller (a module of ``control/`` that declares ``CONTROLLER``,
:data:`cable_yaw.registry.CONTROLLERS`) whose module defines the kernel
:data:`~cable_yaw.registry.KERNEL` at module level gets one branch, in the order of the ids.
Adding a controller is therefore its module and its yaml, nothing else (docs/EXTENDING.md).

The kernel contract, per quadrotor ``i``::

    @jit(inline="always")
    def attitude_moment(i, R, W, J, Rd, eI, CS, C):  # -> (M, rate)

R, Rd, J: row-major 9-tuples (attitude, desired attitude (42), inertia); W body rate (rad/s);
eI the attitude integral of quadrotor i (3); CS the controller state (control/state.py, the
kernel reads its rows i: CS.Wd, CS.Wd_dot, CS.b3d, ...); C the ControlParams. It returns the
body moment M (N m) and the integrand of the attitude integral (zeros if the law has none).

The generated module is written to a file (numba needs a source file for the functions it
compiles and caches; an ``exec``-ed string has none), named by the hash of its text, in a cache
directory: under ``$NUMBA_CACHE_DIR`` if set, else in ``control/__pycache__`` if writable, else in
numba's user-wide cache directory. Never beside the sources of a (possibly read-only) install.
Its text is part of the kernel-source hash of :mod:`cable_yaw._jit`, so a change of the dispatch
recompiles its callers. The text itself is made by :func:`cable_yaw.registry.dispatch_source`
(from the registry alone, so that ``_jit`` can hash it without importing ``control/``).
"""

from __future__ import annotations

import hashlib
import importlib.util
import os
import sys
import tempfile
from pathlib import Path
from types import ModuleType

from cable_yaw.registry import CONTROL_DIR, dispatch_source

MODULE = "cable_yaw.control._attitude_dispatch"  # the generated module's name in sys.modules


def _cache_dir() -> Path:
    """Where the generated module is written (see the module docstring)."""
    given = os.environ.get("NUMBA_CACHE_DIR")
    if given:
        return Path(given) / "cable_yaw_generated"
    in_tree = CONTROL_DIR / "__pycache__"
    try:
        in_tree.mkdir(exist_ok=True)
        if os.access(in_tree, os.W_OK):
            return in_tree
    except OSError:
        pass
    from numba.misc.appdirs import AppDirs  # numba's own user-wide cache directory

    return Path(AppDirs(appname="numba", appauthor=False).user_cache_dir) / "cable_yaw_generated"


def load_dispatch() -> ModuleType:
    """The generated dispatch module (written once per text, atomically; imported once)."""
    if MODULE in sys.modules:
        return sys.modules[MODULE]
    text = dispatch_source()
    folder = _cache_dir()
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"attitude_dispatch_{hashlib.sha256(text.encode()).hexdigest()[:16]}.py"
    if not path.is_file() or path.read_text(encoding="utf-8") != text:
        fd, tmp = tempfile.mkstemp(dir=folder, suffix=".tmp")  # concurrent processes: atomic
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(text)
        os.replace(tmp, path)
    spec = importlib.util.spec_from_file_location(MODULE, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[MODULE] = module
    spec.loader.exec_module(module)
    return module
