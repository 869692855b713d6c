"""The front end of ``cable-yaw stability`` (an entry of the command table in cli/__init__.py).

    cable-yaw stability [--at hover|accel|lap] [--accel A] [--periods K] [--out DIR] [OVERRIDES]
    cable-yaw stability sweep KEY=a:b:n [--at ...] [--out DIR] [OVERRIDES]

Same rules as ``run``: a bad value or option exits 2 with one line, nothing written.
"""

from __future__ import annotations

import sys
from pathlib import Path

from cable_yaw.params import ParameterError

OPTIONS = {"--at": str, "--accel": float, "--periods": int, "--settle": float, "--out": str}


def _options(args: list[str]) -> tuple[dict, list[str]]:
    """Split ``--opt VALUE`` / ``--opt=VALUE`` from the Hydra overrides (ParameterError)."""
    opts, rest = {}, []
    it = iter(args)
    for a in it:
        name, eq, val = a.partition("=")
        if name in OPTIONS:
            if not eq:
                val = next(it, None)
                if val is None:
                    raise ParameterError(f"stability: {name} needs a value")
            try:
                opts[name[2:]] = OPTIONS[name](val)
            except ValueError:
                raise ParameterError(
                    f"stability: {name} = {val!r}: must be a {OPTIONS[name].__name__}"
                ) from None
        elif a.startswith("--"):
            raise ParameterError(f"stability: unknown option {a!r}; allowed: {', '.join(OPTIONS)}")
        else:
            rest.append(a)
    return opts, rest


def _prepared(overrides: list[str]):
    from cable_yaw.cli.app import check_config, compose

    return check_config(compose(overrides))


def main(args: list[str]) -> int:
    """``cable-yaw stability ...``; returns the exit code."""
    from cable_yaw.cli.app import one_line, print_error
    from cable_yaw.stability.operating_points import linearise_prepared

    sweep_mode = bool(args) and args[0] == "sweep"
    try:
        opts, rest = _options(args[1:] if sweep_mode else args)
        at = opts.get("at", "hover")
        kw = {k: opts[k] for k in ("accel", "periods") if k in opts}
        if "settle" in opts:
            kw["settle_s"] = opts["settle"]
        out = Path(opts.get("out", f"outputs/stability/{'sweep_' if sweep_mode else ''}{at}"))
        if sweep_mode:
            from cable_yaw.stability.sweep import parse_range, sweep, write_sweep

            if not rest:
                raise ParameterError("stability sweep: needs KEY=a:b:n")
            key, values = parse_range(rest[0])
            base = rest[1:]
            _prepared(base + [f"{key}={float(values[0])!r}"])  # bad overrides fail here, before any work

            def at_value(v: float):
                return linearise_prepared(_prepared(base + [f"{key}={v!r}"]), at, check=False, **kw)

            result = sweep(key, values, at, at_value)
            for p in result["points"]:
                r = p["spectral_radius"]
                what = p.get("least_stable_mode", p.get("reason", ""))
                print(f"{key} = {p['value']:.6g}: rho = {'-' if r is None else f'{r:.8f}'} {what}")
            for c in result["crossings"]:
                print(f"crossing at {key} = {c['value']:.6g} (stable {c['stable_side']})")
            paths = write_sweep(result, out)
        else:
            from cable_yaw.stability.report import print_modes, write_outputs

            lin = linearise_prepared(_prepared(rest), at, **kw)
            print_modes(lin)
            paths = write_outputs(lin, out)
    except ParameterError as exc:
        print_error(str(exc))
        return 2
    except OSError as exc:
        print_error(f"stability: {exc}")
        return 1
    except Exception as exc:  # Hydra's refusal of an override (unknown key, bad syntax)
        if type(exc).__module__.startswith(("hydra", "omegaconf")):
            print_error(one_line(exc))
            return 2
        raise
    for p in paths:
        print(p)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
