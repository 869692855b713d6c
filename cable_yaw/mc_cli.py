"""The front end of ``cable-yaw mc-report MULTIRUN_DIR [--out DIR]`` (the report itself:
:mod:`cable_yaw.analysis.mc_report`). Bad arguments: one line, exit status 2."""

from __future__ import annotations

from pathlib import Path


def cmd_mc_report(args: list[str]) -> int:
    """Write the report of a Monte Carlo campaign folder and print what it holds."""
    from cable_yaw.analysis.mc_report import NotACampaign, mc_report
    from cable_yaw.cli import UsageError, _check_writable, _cut, _split_out

    rest, out = _split_out(args, "")
    if len(rest) != 1 or not Path(rest[0]).is_dir():
        raise UsageError(
            "mc-report takes one MULTIRUN_DIR: the hydra.sweep.dir of"
            " `cable-yaw run -m +experiment=monte_carlo`"
            f" (got {_cut(' '.join(rest) or 'nothing', 200)})"
        )
    out_dir = out if str(out) not in ("", ".") else None
    if out_dir is not None:
        _check_writable(str(out_dir), "--out")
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
