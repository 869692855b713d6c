"""Monte Carlo at the command line: ``cable-yaw mc-report MULTIRUN_DIR [--out DIR]`` (the report
itself: :mod:`cable_yaw.analysis.mc_report`; bad arguments: one line, exit status 2) and
:func:`monte_carlo`, the Python API that runs ``cable-yaw run -m +experiment=monte_carlo``. The
spec and its draws: :mod:`cable_yaw.monte_carlo`."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from cable_yaw.cli.app import UsageError, check_writable, cut
from cable_yaw.cli.commands import _split_out


def cmd_mc_report(args: list[str]) -> int:
    """Write the report of a Monte Carlo campaign folder and print what it holds."""
    from cable_yaw.analysis.mc_report import NotACampaign, mc_report

    rest, out = _split_out(args, "")
    if len(rest) != 1 or not Path(rest[0]).is_dir():
        raise UsageError(
            "mc-report takes one MULTIRUN_DIR: the hydra.sweep.dir of"
            " `cable-yaw run -m +experiment=monte_carlo`"
            f" (got {cut(' '.join(rest) or 'nothing', 200)})"
        )
    out_dir = out if str(out) not in ("", ".") else None
    if out_dir is not None:
        check_writable(str(out_dir), "--out")
    try:
        summary, paths = mc_report(rest[0], out_dir)
    except NotACampaign as exc:
        raise UsageError(str(exc)) from None
    done, expected = summary["result_jobs"], summary["expected_jobs"]
    print(f"{done} of {expected} jobs are results{' (a partial campaign)' if summary['partial'] else ''}:")
    for label, c in summary["per_condition"].items():
        ci = c["success_wilson95"]
        p = "—" if ci is None else f"{c['success_probability']:.3f} [{ci[0]:.3f}, {ci[1]:.3f}]"
        print(f"  {label}: {c['completed']}/{c['results']} completed, P(success) {p}")
    print("report:")
    for path in paths:
        print(f"  {path}")
    return 0


def monte_carlo(
    overrides: Sequence[str] = (),
    *,
    sweep_dir: str | Path,
    samples: int | None = None,
    seed: int | None = None,
    launcher: str | None = None,
    experiment: str = "monte_carlo",
) -> Path:
    """Run (or resume) a Monte Carlo campaign: ``cable-yaw run -m +experiment=<experiment>
    OVERRIDES`` into ``sweep_dir``, with ``samples``/``seed`` overriding the experiment's and
    ``launcher`` (``joblib``, ``slurm``) the launcher. Returns the sweep folder (give it to
    :func:`cable_yaw.analysis.mc_report.mc_report`). Raises RuntimeError when the command fails
    (its one-line error was printed on stderr)."""
    from cable_yaw.cli import main

    args = ["run", "-m", f"+experiment={experiment}", *overrides, f"hydra.sweep.dir={sweep_dir}"]
    if samples is not None:
        args.append(f"hydra.sweeper.mc.samples={int(samples)}")
    if seed is not None:
        args.append(f"hydra.sweeper.mc.seed={int(seed)}")
    if launcher is not None:
        args.append(f"hydra/launcher={launcher}")
    code = main(args)
    if code != 0:
        raise RuntimeError(f"cable-yaw {' '.join(args)}: exit status {code}")
    return Path(sweep_dir)
