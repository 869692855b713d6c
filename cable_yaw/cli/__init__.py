"""The command line ``cable-yaw COMMAND [ARGS]``: the argv front end and the subcommand table.

``run`` is the Hydra app (:mod:`cable_yaw.cli.app`: the schemas, composition, validation of every
job, the ``@hydra.main`` task); the other commands' front ends are in :mod:`cable_yaw.cli.commands`.
Hydra lives in this package and in our sweeper plugin (hydra_plugins/cable_yaw_sweeper) and nowhere
else.
"""

from __future__ import annotations

import importlib
import sys
from collections.abc import Callable

from cable_yaw.cli.app import (
    EXIT_INTERRUPTED,
    EXIT_OS_ERROR,
    UsageError,
    cmd_run,
    cut,
    os_error_line,
    print_error,
)
from cable_yaw.cli.commands import _cmd_animate, _cmd_figures, _cmd_plot, _cmd_sweep_report, _cmd_tables

USAGE = """usage: cable-yaw COMMAND [ARGS]

commands:
  tables [OVERRIDES] [--out DIR]
                         reproduce Tables 5 and 6 (and the labelled fast-feasible table) under the
                         working and the paper-literal allocation readings; reuses finished runs.
                         Writes Markdown, CSV and LaTeX to outputs/tables/.
  figures [OVERRIDES] [--out DIR]
                         Figures 7-12 (and their T = 12 s versions) and the speed-sweep figure, as
                         PNG and PDF in outputs/figures/ (runs shared with `tables`).
  plot RUN.h5 [--out DIR]        overview and snapshot figures of any run
  animate RUN.h5 [--out FILE]    a GIF (or .mp4 with ffmpeg) of a run
  sweep-report MULTIRUN_DIR      one row per job (CSV, Markdown) and plots over the swept parameters
  stability [--at hover|accel|lap] [OVERRIDES] | stability sweep KEY=a:b:n [--at ...] [OVERRIDES]
                         the closed loop linearised: least stable modes, stability.json, eigenvalues.png
  mc-report MULTIRUN_DIR [--out DIR]
                         a Monte Carlo campaign (run -m +experiment=monte_carlo): success
                         probabilities, metric distributions, paired GC - DYGC differences
  run [-m] [OVERRIDES]   simulate one run (or, with -m, a Hydra multirun sweep); writes run.h5 and
                         metrics.json in the run's output directory. Examples:
                           cable-yaw run controller=dygc traj=fast
                           cable-yaw run -m controller=gc,dygc gains.ky=0.1,0.3,1
                         Hydra's own flags work too: --cfg job, --help, hydra.run.dir=DIR.
"""

# front ends of the features' commands ("module:function(args) -> int"), imported on use so that
# `cable-yaw run` does not load them
FEATURE_COMMANDS = {
    "stability": "cable_yaw.cli.stability:main",
    "mc-report": "cable_yaw.cli.monte_carlo:cmd_mc_report",
}


def _feature_command(target: str) -> Callable[[list[str]], int]:
    module, function = target.split(":")

    def command(args: list[str]) -> int:
        return getattr(importlib.import_module(module), function)(args)

    return command


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or argv[0] in ("-h", "--help", "help"):
        print(USAGE)
        return 0 if argv else 2
    cmd, rest = argv[0], argv[1:]
    if cmd == "run":
        try:
            return cmd_run(rest)
        except UsageError as exc:
            print_error(str(exc))
            return 2
        except KeyboardInterrupt:  # before Hydra started (composing, validating)
            print("cable-yaw: interrupted (Ctrl-C)", file=sys.stderr)
            return EXIT_INTERRUPTED
    commands = {
        "tables": _cmd_tables, "figures": _cmd_figures, "plot": _cmd_plot, "animate": _cmd_animate,
        "sweep-report": _cmd_sweep_report,
        **{name: _feature_command(module) for name, module in FEATURE_COMMANDS.items()},
    }  # fmt: skip
    if cmd in commands:
        try:
            return commands[cmd](rest)
        except UsageError as exc:
            print_error(str(exc))
            return 2
        except KeyboardInterrupt:  # runs already finished are kept; the interrupted one is logged as such
            print(f"cable-yaw: {cmd} interrupted (Ctrl-C)", file=sys.stderr)
            return EXIT_INTERRUPTED
        except OSError as exc:  # the edge: a full disk, a file where a folder belongs, ...
            print_error(f"{cmd}: {os_error_line(exc)}")
            return EXIT_OS_ERROR
    allowed = ", ".join(["run", *commands])
    print_error(f"unknown command {cut(repr(cmd), 60)}; allowed: {allowed} (see cable-yaw --help)")
    return 2
