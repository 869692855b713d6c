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

import cable_yaw.registry as R  # noqa: E402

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


def test_adding_a_controller_file_registers_it_and_undispatched_it_is_refused(tmp_path):
    """In a copy of the package: one new file in control/ is a registered, composable controller
    name; without its branch in control/attitude.py it is refused before anything runs."""
    pkg = Path(R.__file__).resolve().parent
    shutil.copytree(pkg, tmp_path / "cable_yaw", ignore=shutil.ignore_patterns("__pycache__"))
    (tmp_path / "cable_yaw" / "control" / "toy_pd.py").write_text(TOY)
    code = (
        "import cable_yaw.registry as R, cable_yaw.config as C\n"
        "from cable_yaw.params import ParameterError\n"
        "from cable_yaw.sim.runner import prepare\n"
        "assert R.CONTROLLERS.id('toy_pd') == 7 and 'toy_pd' in C.ControllerName.__members__\n"
        "cfg = C.RunConfig(); cfg.controller.name = C.ControllerName.toy_pd\n"
        "try:\n    prepare(cfg)\nexcept ParameterError as e:\n    print(e)\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, check=True,
        env={"PYTHONPATH": str(tmp_path), "PATH": "/usr/bin:/bin", "NUMBA_DISABLE_JIT": "1"},
    )  # fmt: skip
    assert out.stdout.strip() == (
        "controller.name = 'toy_pd': id 7 has no branch in control/attitude.py (registered only)"
    )
