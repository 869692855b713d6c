"""The extension points of docs/EXTENDING.md: what a new trajectory or controller has to
provide, and that a half-registered one is refused loudly."""

from dataclasses import dataclass

import pytest

from cable_yaw.config import TRAJECTORY_SCHEMAS, TrajectoryBaseConfig
from cable_yaw.scenario import trajectories as T


def test_every_trajectory_schema_names_its_builder():
    for kind, schema in TRAJECTORY_SCHEMAS.items():
        assert schema.kind == kind  # the default kind selects the schema itself
        assert T.TRAJECTORIES[kind] == T._builder(kind, schema)
        assert callable(T.TRAJECTORIES[kind])


def test_a_schema_without_builder_is_refused():
    @dataclass
    class NoBuilder(TrajectoryBaseConfig):
        kind: str = "nobuilder"

    with pytest.raises(RuntimeError, match="NoBuilder.*names no builder"):
        T._builder("nobuilder", NoBuilder)


def test_builder_resolves_a_dotted_attribute():
    @dataclass
    class Other(TrajectoryBaseConfig):
        builder = "cable_yaw.scenario.step:HoverStep.from_config"  # a ClassVar in a real schema

    from cable_yaw.scenario.step import HoverStep

    assert T._builder("x", Other) == HoverStep.from_config


# ---- controllers: a kernel module declares its registry entry ---------------------------------
import shutil  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

import cable_yaw.registry as R  # noqa: E402
from cable_yaw import load_run  # noqa: E402

TOY = '''"""A toy law."""
CONTROLLER = {"name": "toy_pd", "id": 7, "doc": "a toy"}


def make_own_params(given, gains, P):
    return ()
'''


def test_each_controller_is_declared_by_its_own_module():
    import importlib

    for opt in R.CONTROLLERS:
        module = importlib.import_module(opt.builder.partition(":")[0])
        assert module.CONTROLLER == {"name": opt.name, "id": opt.id, "doc": opt.doc}
        assert callable(opt.build())


def test_declared_options_reads_the_files_of_a_folder(tmp_path):
    (tmp_path / "toy_pd.py").write_text(TOY)
    (tmp_path / "helper.py").write_text("X = 1\nCONTROLLER_ID = 3\n")  # no declaration
    assert R.declared_options(tmp_path, "pkg") == [("toy_pd", 7, "a toy", "pkg.toy_pd:make_own_params")]
    (tmp_path / "bad.py").write_text("CONTROLLER = dict(name='x', id=1)\n")  # not a literal
    with pytest.raises(RuntimeError, match=r"bad.py: CONTROLLER must be a literal dict"):
        R.declared_options(tmp_path, "pkg")
    (tmp_path / "bad.py").write_text("CONTROLLER = {'name': 'x', 'id': '1'}\n")
    with pytest.raises(RuntimeError, match="int 'id'"):
        R.declared_options(tmp_path, "pkg")


def _package_copy(root: Path) -> Path:
    """A copy of the package, its configs and the Hydra plugins in ``root`` (no caches)."""
    src = Path(R.__file__).resolve().parents[1]
    for d in ("cable_yaw", "conf", "hydra_plugins"):
        shutil.copytree(src / d, root / d, ignore=shutil.ignore_patterns("__pycache__"))
    return root


def _env(root: Path, **extra: str) -> dict[str, str]:
    return {"PYTHONPATH": str(root), "PATH": "/usr/bin:/bin", "HOME": str(root), **extra}


def test_a_controller_module_without_its_kernel_is_refused(tmp_path):
    """In a copy of the package: a module of control/ that declares CONTROLLER is a registered,
    composable controller name; without the ``attitude_moment`` kernel it gets no branch in the
    generated dispatch and is refused before anything runs."""
    root = _package_copy(tmp_path)
    (root / "cable_yaw" / "control" / "toy_pd.py").write_text(TOY)
    code = (
        "import cable_yaw.registry as R, cable_yaw.config as C\n"
        "from cable_yaw.params import ParameterError\n"
        "from cable_yaw.control.attitude import DISPATCHED_CONTROLLERS\n"
        "from cable_yaw.sim.runner import prepare\n"
        "assert R.CONTROLLERS.id('toy_pd') == 7 and 'toy_pd' in C.ControllerName.__members__\n"
        "assert 7 not in DISPATCHED_CONTROLLERS\n"
        "cfg = C.RunConfig(); cfg.controller.name = C.ControllerName.toy_pd\n"
        "try:\n    prepare(cfg)\nexcept ParameterError as e:\n    print(e)\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], cwd=root, capture_output=True, text=True, check=True,
        env=_env(root, NUMBA_DISABLE_JIT="1", NUMBA_CACHE_DIR=str(root / "nc")),
    )  # fmt: skip
    assert out.stdout.strip() == (
        "controller.name = 'toy_pd': id 7 has no branch in the attitude dispatch: its module defines "
        "no attitude_moment kernel (registered only; control/dispatch.py)"
    )


# A new attitude controller, complete: its module (registry entry, parameter builder, kernel) ...
TOY_CONTROLLER = '''"""PD on SO(3) without feed-forward (a toy): M = -g (k_R e_R + k_W Omega), body, N m,
with GC's diagonal gains (63) scaled by its own parameter g."""

from cable_yaw._jit import jit
from cable_yaw.control.cooperative import attitude_errors
from cable_yaw.control.params import own_params

CONTROLLER = {"name": "toy_pd", "id": 7, "doc": "a toy PD"}


def make_own_params(given, gains, P):
    return own_params("controller.params", given, {"g": 1.0})


@jit(inline="always")
def attitude_moment(i, R, W, J, Rd, eI, CS, C):
    eR, _, _ = attitude_errors(R, Rd, W, W)
    g = C.own[0]
    M1 = -g * (C.kb * eR[0] + C.kwb * W[0])
    M2 = -g * (C.kb * eR[1] + C.kwb * W[1])
    return (M1, M2, -g * (C.ky * eR[2] + C.kwy * W[2])), (0.0, 0.0, 0.0)
'''
# ... and its yaml
TOY_CONTROLLER_YAML = """defaults:
  - _readings
  - _self_

name: toy_pd
params:
  g: 1.2
"""
# A new trajectory, complete: its module (schema, registry entry, path) ...
TOY_TRAJECTORY = '''"""x0d(t) = p + c t^4 e1 from rest (the test's toy; inertial, e3 down, SI units)."""

from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

from cable_yaw.config import TrajectoryBaseConfig
from cable_yaw.scenario.reference import PreparedPath, prep_times, yaw_choice

TRAJECTORY = {"kind": "quartic", "schema": "QuarticConfig", "doc": "a toy path"}


@dataclass
class QuarticConfig(TrajectoryBaseConfig):
    builder: ClassVar[str] = "cable_yaw.scenario.quartic:Quartic.from_config"
    kind: str = "quartic"
    name: str = "quartic"
    start: Any = field(default_factory=lambda: [0.0, 0.0, -1.0])
    c: float = 0.1  # m/s^4
    ascent_time: float = 5.0
    hover_time: float = 5.0
    yaw_mode: str = "fixed"
    yaw: float = 0.0


class Quartic(PreparedPath):
    def __init__(self, p, c, ascent, hover, yaw_mode, yaw):
        super().__init__(ascent, hover, 0.0, yaw_mode, yaw)
        self.p, self.c = p, c

    @classmethod
    def from_config(cls, cfg):
        p = np.array(cfg.start, float)
        return cls(p, float(cfg.c), *prep_times("traj", cfg), *yaw_choice("traj", cfg))

    def path(self, t):
        e, c, t = np.array([1.0, 0.0, 0.0]), self.c, t[:, None]
        return self.p + c * t**4 * e, 4 * c * t**3 * e, 12 * c * t**2 * e, 24 * c * t * e
'''
# ... and its yaml
TOY_TRAJECTORY_YAML = """defaults:
  - schema_quartic
  - _self_

name: quartic
c: 0.2
"""


@pytest.mark.slow
def test_a_controller_and_a_trajectory_in_two_files_each_run_end_to_end(tmp_path):
    """In a copy of the package, the two files of a new controller and the two of a new
    trajectory (nothing else edited) make ``cable-yaw run controller=toy_pd traj=quartic`` run,
    compiled, from an empty numba cache: the log's commanded moments are the toy law's on the
    logged states, and its desired positions are the toy path's."""
    root = _package_copy(tmp_path / "src")
    files = {
        "cable_yaw/control/toy_pd.py": TOY_CONTROLLER,
        "conf/controller/toy_pd.yaml": TOY_CONTROLLER_YAML,
        "cable_yaw/scenario/quartic.py": TOY_TRAJECTORY,
        "conf/traj/quartic.yaml": TOY_TRAJECTORY_YAML,
    }
    for name, text in files.items():
        (root / name).write_text(text)
    out = tmp_path / "run"
    p = subprocess.run(
        [sys.executable, "-m", "cable_yaw.cli", "run", "controller=toy_pd", "traj=quartic", "sim.t_end=0.2",
         f"hydra.run.dir={out}"],
        cwd=root, capture_output=True, text=True, timeout=1200,
        env=_env(root, NUMBA_CACHE_DIR=str(tmp_path / "nc")),
    )  # fmt: skip
    assert p.returncode == 0, p.stderr
    # the generated dispatch went to the cache directory, not into the sources
    assert not list((root / "cable_yaw").rglob("attitude_dispatch_*.py"))
    assert list((tmp_path / "nc").rglob("attitude_dispatch_*.py"))

    log = load_run(out / "run.h5")
    assert log.attrs["status"] == "completed" and log.attrs["traj"] == "quartic"
    assert log.attrs["config"]["controller"]["name"] == "toy_pd"
    assert (out / "metrics.json").exists()
    R_, Rd = log["quadrotors/attitude"], log["quadrotors/attitude_desired"]
    E = np.einsum("kiba,kibc->kiac", Rd, R_) - np.einsum("kiba,kibc->kiac", R_, Rd)  # Rd^T R - R^T Rd
    eR = 0.5 * np.stack([E[..., 2, 1], E[..., 0, 2], E[..., 1, 0]], axis=-1)
    W = log["quadrotors/angular_velocity"]
    gains = log.attrs["config"]["gains"]
    kR = np.array([gains["kb"], gains["kb"], gains["ky"]])
    kW = np.array([gains["kwb"], gains["kwb"], gains["kwy"]])
    np.testing.assert_allclose(
        log["quadrotors/moment_command"], -1.2 * (kR * eR + kW * W), rtol=1e-9, atol=1e-12
    )
    t = np.clip(log.time, 0.0, None)[:, None]
    x = np.array([0.0, 0.0, -1.0]) + 0.2 * t**4 * np.array([1.0, 0.0, 0.0])
    np.testing.assert_allclose(log["payload/position_desired"], x, rtol=0, atol=1e-12)
    assert log.time[-1] > 0.15
