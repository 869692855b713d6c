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
import json  # noqa: E402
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


def _rotation(rng: np.random.Generator) -> np.ndarray:
    """A random rotation matrix (QR of a Gaussian matrix, det +1)."""
    q, r = np.linalg.qr(rng.normal(size=(3, 3)))
    q = q * np.sign(np.diag(r))
    return q if np.linalg.det(q) > 0 else -q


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
TOY_CONTROLLER = '''"""GC without its integral, feedback gains scaled by g (a toy; body frame, N m):
M = -g (k_R e_R + k_W e_W) + W_r x J W_r + J R^T R_d Wd',  W_r = R^T R_d Wd, k_R, k_W of (63)."""

from cable_yaw._jit import jit
from cable_yaw.control.cooperative import attitude_errors
from cable_yaw.control.params import own_params
from cable_yaw.geometry import add, cross, matTmul, matvec, row3

CONTROLLER = {"name": "toy_pd", "id": 7, "doc": "a toy PD"}


def make_own_params(given, gains, P):
    return own_params("controller.params", given, {"g": 1.0})


@jit(inline="always")
def attitude_moment(i, R, W, J, Rd, eI, CS, C):
    eR, eW, Wr = attitude_errors(R, Rd, W, row3(CS.Wd, i))
    g = C.own[0]
    fb = (
        -g * (C.kb * eR[0] + C.kwb * eW[0]),
        -g * (C.kb * eR[1] + C.kwb * eW[1]),
        -g * (C.ky * eR[2] + C.kwy * eW[2]),
    )
    ff = add(cross(Wr, matvec(J, Wr)), matvec(J, matvec(matTmul(R, Rd), row3(CS.Wd_dot, i))))
    return add(fb, ff), (0.0, 0.0, 0.0)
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
    compiled, from an empty numba cache: the generated dispatch's branch of the new id computes the
    toy law (against a numpy transcription, on a random state), and the log's desired positions
    are the toy path's."""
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
    # the law that ran: the generated dispatch's branch of id 7, called on random states, against
    # a numpy transcription of the toy law
    code = (
        "import json, numpy as np, cable_yaw\n"
        "from cable_yaw.control.attitude import controller_moment\n"
        "from cable_yaw.control.state import make_ctrl_state\n"
        "from cable_yaw.sim.runner import prepare\n"
        "pp = prepare(cable_yaw.compose(['controller=toy_pd']))\n"
        "x = json.loads(input())\n"
        "CS = make_ctrl_state(4); CS.Wd[1] = x['Wd']; CS.Wd_dot[1] = x['Wd_dot']\n"
        "t = lambda k: tuple(np.ravel(x[k]))\n"
        "print(json.dumps(controller_moment(1, t('R'), t('W'), t('J'), t('Rd'), (0.0,) * 3, CS, pp.C)))\n"
    )
    rng = np.random.default_rng(7)
    x = {
        "R": _rotation(rng), "Rd": _rotation(rng), "W": rng.normal(size=3), "Wd": rng.normal(size=3),
        "Wd_dot": rng.normal(size=3), "J": np.diag([0.0025, 0.0026, 0.0043]),
    }  # fmt: skip
    p = subprocess.run(
        [sys.executable, "-c", code], cwd=root, capture_output=True, text=True, timeout=1200,
        input=json.dumps({k: v.tolist() for k, v in x.items()}),
        env=_env(root, NUMBA_CACHE_DIR=str(tmp_path / "nc")),
    )  # fmt: skip
    assert p.returncode == 0, p.stderr
    known, M, rate = json.loads(p.stdout)
    gains = log.attrs["config"]["gains"]
    kR = np.array([gains["kb"], gains["kb"], gains["ky"]])
    kW = np.array([gains["kwb"], gains["kwb"], gains["kwy"]])
    R, Rd, W, J = x["R"], x["Rd"], x["W"], x["J"]
    S = Rd.T @ R - R.T @ Rd
    eR = 0.5 * np.array([S[2, 1], S[0, 2], S[1, 0]])
    Wr = R.T @ Rd @ x["Wd"]
    expected = -1.2 * (kR * eR + kW * (W - Wr)) + np.cross(Wr, J @ Wr) + J @ R.T @ Rd @ x["Wd_dot"]
    assert known and rate == [0.0, 0.0, 0.0]
    np.testing.assert_allclose(M, expected, rtol=1e-12, atol=1e-15)
    hover = log.time >= -4.99  # after the generic ascent (5 s): the hover at the start, then the path
    t = np.clip(log.time[hover], 0.0, None)[:, None]
    x = np.array([0.0, 0.0, -1.0]) + 0.2 * t**4 * np.array([1.0, 0.0, 0.0])
    np.testing.assert_allclose(log["payload/position_desired"][hover], x, rtol=0, atol=1e-12)
    assert log.time[-1] > 0.15
