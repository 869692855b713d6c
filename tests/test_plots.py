"""Figures and the animation, drawn from real (short) run logs: every figure renders with Agg, has
the panels and lines it promises, labels with units, and writes valid PNG / PDF / GIF files."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from matplotlib.image import imread

from cable_yaw import compose, load_run
from cable_yaw.analysis import animate, plots, scene
from cable_yaw.analysis.plots import GID_STATUS, data_lines
from cable_yaw.runs.run import run
from cable_yaw.sim.runner import prepare

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
RUNS = {
    "gc_slow": ["controller=gc", "traj=slow", "sim.t_end=2"],
    "dygc_slow": ["controller=dygc", "traj=slow", "sim.t_end=2"],
    "gc_fast": ["controller=gc", "traj=fast", "sim.t_end=2"],  # diverges in lap 1
    "dygc_n3": [
        "controller=dygc",
        "traj=slow",
        "sim.t_end=1",
        "plant.attachment_points=[[0.1,-0.9,-0.1],[-0.1,0.0,-0.1],[0.1,0.9,-0.1]]",
        "heading.viewpoints=[[-6,0],[0,2],[6,0]]",
    ],
}


@pytest.fixture(scope="module")
def run_paths(tmp_path_factory) -> dict[str, Path]:
    root = tmp_path_factory.mktemp("plot_runs")
    out = {}
    for name, overrides in RUNS.items():
        res = run(prepare(compose(overrides)), root / name, overrides=overrides, show=False)
        out[name] = res.path
    return out


@pytest.fixture(scope="module")
def logs(run_paths):
    return {name: load_run(p) for name, p in run_paths.items()}


def _check_png(path: Path, min_size: tuple[int, int] = (200, 200)) -> None:
    data = path.read_bytes()
    assert data[:8] == PNG_MAGIC, path
    img = imread(path)
    assert img.ndim == 3 and img.shape[2] in (3, 4)
    assert img.shape[0] >= min_size[0] and img.shape[1] >= min_size[1]
    assert float(np.std(img[..., :3])) > 0.01  # not a blank image


def _check_pdf(path: Path) -> None:
    data = path.read_bytes()
    assert data[:5] == b"%PDF-" and b"%%EOF" in data[-64:] and len(data) > 1000


def test_logs_are_what_the_tests_assume(logs):
    assert logs["gc_slow"].attrs["status"] == "completed" and logs["gc_slow"].time[-1] > 1.5
    assert logs["gc_fast"].attrs["status"] == "diverged"
    assert logs["gc_fast"].time[-1] < logs["gc_slow"].time[-1]
    assert logs["dygc_n3"].n == 3


def test_attitude_errors_panels_lines_labels(logs, tmp_path):
    pair = {"GC": logs["gc_slow"], "DYGC": logs["dygc_slow"]}
    fig = plots.figure_attitude_errors(pair)
    axes = [ax for ax in fig.axes if ax.get_visible()]
    assert len(axes) == 4
    for i, ax in enumerate(axes):
        lines = data_lines(ax)
        assert len(lines) == 2 * 2  # 2 controllers x (tilt, heading)
        assert [ln.get_linestyle() for ln in lines] == ["-", "--", "-", "--"]
        assert lines[0].get_color() == lines[1].get_color() != lines[2].get_color()
        assert "(deg)" in ax.get_ylabel() and f"Q{i + 1}" in ax.get_title()
        t = lines[0].get_xdata()
        assert t.min() >= -1e-9 and t.max() == pytest.approx(logs["gc_slow"].time[-1])  # default window
        # degrees, the logged data (rad) converted
        tilt = np.degrees(logs["gc_slow"]["errors/quadrotor_tilt"][logs["gc_slow"].time >= -1e-9, i])
        np.testing.assert_allclose(lines[0].get_ydata(), tilt)
    assert axes[-1].get_xlabel() == "t (s)"
    assert "GC" in fig.get_suptitle() and "DYGC" in fig.get_suptitle() and "slow" in fig.get_suptitle()
    # colours are per controller name, not per position in the dict
    swapped = plots.figure_attitude_errors({"DYGC": logs["dygc_slow"], "GC": logs["gc_slow"]})
    assert data_lines(swapped.axes[0])[2].get_color() == data_lines(fig.axes[0])[0].get_color()
    # an explicit window
    win = plots.figure_attitude_errors(pair, window=(0.5, 1.0))
    t = data_lines(win.axes[0])[0].get_xdata()
    assert t.min() >= 0.5 - 1e-9 and t.max() <= 1.0 + 1e-9
    paths = plots.save_figure(fig, tmp_path / "fig7")
    assert [p.name for p in paths] == ["fig7.png", "fig7.pdf"]
    _check_png(paths[0])
    _check_pdf(paths[1])
    assert not list(tmp_path.glob(".*tmp*"))  # no temporary file left behind


def test_attitude_errors_any_n(logs):
    fig = plots.figure_attitude_errors({"DYGC": logs["dygc_n3"]}, window=(-40.0, 1.0))
    visible = [ax for ax in fig.axes if ax.get_visible()]
    assert len(fig.axes) == 4 and len(visible) == 3  # ceil(3/2) x 2 grid, one panel hidden
    assert all(len(data_lines(ax)) == 2 for ax in visible)


def test_payload_position_error(logs, tmp_path):
    fig = plots.figure_payload_position_error({"GC": logs["gc_slow"], "DYGC": logs["dygc_slow"]})
    assert len(fig.axes) == 3
    for j, ax in enumerate(fig.axes):
        assert len(data_lines(ax)) == 2
        assert "(m" in ax.get_ylabel() and "xyz"[j] in ax.get_ylabel()
        e = logs["gc_slow"]["errors/payload_position"][logs["gc_slow"].time >= -1e-9, j]
        np.testing.assert_allclose(data_lines(ax)[0].get_ydata(), e)
    assert fig.axes[-1].get_xlabel() == "t (s)"
    _check_png(plots.save_figure(fig, tmp_path / "fig8", ("png",))[0])


def test_diverged_log_renders_and_is_marked(logs, tmp_path):
    g = logs["gc_fast"]
    t_div = g.attrs["status_time"]
    pair = {"GC": g, "DYGC": logs["dygc_slow"]}
    for make in (plots.figure_attitude_errors, plots.figure_payload_position_error):
        fig = make(pair, window=(-15.0, 2.0))
        assert "diverged at t =" in fig.get_suptitle()
        assert f"{t_div:.2f}" in fig.get_suptitle()
        marks = [ln for ln in fig.axes[0].get_lines() if ln.get_gid() == GID_STATUS]
        assert len(marks) == 1 and marks[0].get_xdata()[0] == pytest.approx(t_div)
        _check_png(plots.save_figure(fig, tmp_path / make.__name__, ("png",))[0])
    # only the diverged log, default window: it never reaches t = 0, so the whole log is shown
    fig = plots.figure_attitude_errors({"GC": g})
    assert "diverged at t =" in fig.get_suptitle() and "whole log" in fig.get_suptitle()
    assert data_lines(fig.axes[0])[0].get_xdata().size == g.N
    ov = plots.figure_run_overview(g)
    assert (
        "diverged at t =" in ov.get_suptitle() and "GC" in ov.get_suptitle() and "fast" in ov.get_suptitle()
    )
    assert all(any(ln.get_gid() == GID_STATUS for ln in ax.get_lines()) for ax in ov.axes)
    lo, hi = ov.axes[0].get_xlim()
    assert lo <= g.time[0] and hi > t_div  # the marker is inside the frame


def test_run_overview(logs, tmp_path):
    g = logs["dygc_slow"]
    fig = plots.figure_run_overview(g)
    assert len(fig.axes) == 5
    counts = [len(data_lines(ax)) for ax in fig.axes]
    assert counts == [3, g.n, g.n, g.n, 3]
    units = ["(m)", "(deg)", "(deg)", "(N)", "(%)"]
    for ax, u in zip(fig.axes, units, strict=True):
        assert u in ax.get_ylabel()
    assert fig.axes[-1].get_xlabel() == "t (s)"
    assert "DYGC" in fig.get_suptitle() and "slow" in fig.get_suptitle() and "completed" in fig.get_suptitle()
    sat = data_lines(fig.axes[4])[0].get_ydata()
    assert np.nanmin(sat) >= 0.0 and np.nanmax(sat) <= 100.0
    low, high = plots.rotor_saturation(g)
    f = g["quadrotors/rotor_thrust_command"]
    np.testing.assert_allclose(low, np.mean(f.reshape(g.N, -1) <= 1e-9, axis=1))
    assert np.all((low + high) <= 1.0)
    paths = plots.save_figure(fig, tmp_path / "sub" / "overview")
    _check_png(paths[0])
    _check_pdf(paths[1])


def test_snapshots(logs, tmp_path):
    g = logs["dygc_slow"]
    times = [-0.5, 0.0, 1.0, 50.0]  # the last is outside the log
    fig = scene.figure_snapshots(g, times)
    assert len(fig.axes) == 4 and all(ax.name == "3d" for ax in fig.axes)
    assert "DYGC" in fig.get_suptitle() and "slow" in fig.get_suptitle()
    n = g.n
    for ax, t in zip(fig.axes[:3], times[:3], strict=True):
        labels = [ln.get_label() for ln in ax.get_lines()]
        assert "reference path" in labels and "payload rod" in labels and "viewpoints" in labels
        assert sum(lab.startswith("Q") for lab in labels) == n
        k = scene.sample_index(g, t)
        rod = next(ln for ln in ax.get_lines() if ln.get_label() == "payload rod")
        xs, ys, hs = rod.get_data_3d()
        centre = np.array([xs.mean(), ys.mean(), -hs.mean()])
        np.testing.assert_allclose(centre, g["payload/position"][k], atol=1e-9)  # rod centred on x0
        crosses = next(ln for ln in ax.get_lines() if ln.get_label() == "viewpoints")
        np.testing.assert_allclose(crosses.get_data_3d()[2], -g["quadrotors/position"][k, :, 2])
        assert "x (m)" in ax.get_xlabel() and "(m)" in ax.get_zlabel()
        y0, y1 = ax.get_ylim()
        assert y0 > y1  # y inverted: seen as a rotation of the z-down world, not a mirror
    assert any(txt.get_gid() == "outside" for txt in fig.axes[3].texts)
    assert "not in the log" in fig.axes[3].texts[0].get_text()
    paths = plots.save_figure(fig, tmp_path / "snap")
    _check_png(paths[0])
    _check_pdf(paths[1])
    with pytest.raises(ValueError):
        scene.figure_snapshots(g, [])


def test_plot_run_writes_files(run_paths, tmp_path):
    written = scene.plot_run(run_paths["dygc_slow"])
    default_dir = run_paths["dygc_slow"].parent / "figures"
    assert {p.name for p in written} == {"overview.png", "overview.pdf", "snapshots.png", "snapshots.pdf"}
    assert all(p.parent == default_dir and p.stat().st_size > 1000 for p in written)
    _check_png(default_dir / "snapshots.png")
    # a run that diverged before the yaw switch: still an overview and snapshots (its last seconds)
    written = scene.plot_run(run_paths["gc_fast"], tmp_path / "div")
    assert {p.name for p in written} == {"overview.png", "overview.pdf", "snapshots.png", "snapshots.pdf"}
    _check_png(tmp_path / "div" / "overview.png")


def test_animate_run_gif(run_paths, tmp_path):
    from PIL import Image

    out = animate.animate_run(
        run_paths["dygc_slow"], tmp_path / "a.gif", fps=10, speed=1.0, t_range=(0.0, 0.5)
    )
    assert out == tmp_path / "a.gif" and out.stat().st_size > 1000
    with Image.open(out) as im:
        assert im.format == "GIF" and im.n_frames == 6 and im.size[0] > 300
        im.seek(im.n_frames - 1)
        assert np.asarray(im.convert("RGB")).std() > 1.0
    assert not list(tmp_path.glob(".*tmp*"))
    # the default output sits next to the log; a diverged run ends on its last instant
    out = animate.animate_run(run_paths["gc_fast"], t_range=(-20.0, 5.0), fps=1.0, speed=20.0)
    assert out == run_paths["gc_fast"].parent / "animation.gif"
    with Image.open(out) as im:
        assert im.n_frames >= 2


def test_frame_indices(logs):
    g = logs["gc_slow"]
    idx = animate.frame_indices(g, fps=20, speed=2.0)  # default range [-5, 20] s clipped to the log
    t = g.time[idx]
    assert t[0] == pytest.approx(-5.0, abs=0.006) and t[-1] == pytest.approx(g.time[-1])
    np.testing.assert_allclose(np.diff(t)[:-1], 0.1, atol=0.006)
    assert len(animate.frame_indices(g, fps=20, speed=0.1, max_frames=50)) <= 51
    # a run that ended before the default range: its last 25 s
    d = logs["gc_fast"]
    idx = animate.frame_indices(d)
    assert d.time[idx[-1]] == pytest.approx(d.time[-1]) and d.time[idx[0]] < d.time[-1] - 20.0
    with pytest.raises(ValueError, match="no finite sample"):
        animate.frame_indices(d, t_range=(10.0, 20.0))


def test_animate_run_bad_output(run_paths, tmp_path, monkeypatch):
    with pytest.raises(ValueError, match=r"\.gif or \.mp4"):
        animate.animate_run(run_paths["gc_slow"], tmp_path / "a.avi")
    monkeypatch.setattr(animate.shutil, "which", lambda name: None)
    with pytest.raises(RuntimeError, match="ffmpeg"):
        animate.animate_run(run_paths["gc_slow"], tmp_path / "a.mp4")
    assert not list(tmp_path.iterdir())
