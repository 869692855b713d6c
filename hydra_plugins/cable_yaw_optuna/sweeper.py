"""Hydra's Optuna sweeper (``hydra-optuna-sweeper``) with cable-yaw's guarantees.

``hydra/sweeper=cable_yaw_optuna``: a wrapper of the stock :class:`OptunaSweeperImpl` (the stock
``hydra/sweeper=optuna`` is refused by the CLI: it validates nothing and needs the task to return the
number; a config file named ``optuna`` cannot shadow it, Hydra matches it against the stock schema of
that name). It keeps the stock search-space grammar (``hydra.sweeper.params``:
``tag(log, interval(a, b))``, ``choice(...)``, ``range(...)``), samplers (``hydra/sweeper/sampler=tpe``,
``cmaes``, ``nsgaii``, ``random``, ...) and directions (one or several: multi-objective), and adds what
the stock loop does not give:

* **The objective from the run's record.** Each trial is an ordinary run (``run.h5``, ``metrics.json``
  in ``<sweep dir>/<trial number>``); its values are :func:`cable_yaw.analysis.objective.objective_values`
  of its ``metrics.json`` for ``hydra.sweeper.objective.metrics`` (one per direction), with the stated
  divergence penalty. The task returns its status, as for every sweep (the stock loop needs it to
  return the number).
* **A search space checked before any trial**: an empty or reversed range, an unknown key, a value
  outside what the config allows at either corner of the box, an unknown objective metric, a metric
  count that differs from the direction count, or gains that saturate the rotors at hover at the
  box's upper corner (:mod:`cable_yaw.control.hover_headroom`) exit 2 with one line, before the sweep
  folder is created.
* **Every trial validated before it runs**: a sampled config the runner would refuse (or one that
  saturates at hover) is told to Optuna as PRUNED with its reason (user attribute ``refused``) and
  printed; it is never launched.
* **Resumable**: the study is an SQLite file in the sweep folder (:data:`STUDY_FILE`; ``storage``
  overrides it), with a fixed name. A re-run into the same folder continues the study: ``n_trials``
  is the study's total, the trials already finished count and are not run again, the trial numbers
  (and job folders) go on from the last. A trial left RUNNING by a killed sweep (or Ctrl-C) is marked
  FAIL with ``interrupted`` and does not count. A study made with another search space or objective
  is refused.

Trials are asked ``n_jobs`` at a time and run by the launcher together (``hydra/launcher=joblib``
runs a batch in parallel); each batch is sampled without the results of its own trials.
"""

import functools
import json
import logging
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from hydra.core.config_store import ConfigStore
from hydra.errors import HydraException
from hydra.plugins.sweeper import Sweeper
from hydra.types import HydraContext, TaskFunction
from omegaconf import MISSING, DictConfig, OmegaConf, open_dict

from cable_yaw.analysis.optuna_report import STUDY_FILE  # the study's SQLite file in the sweep folder

# Hydra's plugin scan executes every module of hydra_plugins again, even one already imported: the
# stock plugin's modules and our grid sweeper's are imported only once the scan is over (in the
# sweeper's methods), so that the classes used here are the ones its configs are made of.

log = logging.getLogger(__name__)
STUDY_NAME = "cable_yaw"


@dataclass
class ObjectiveConf:
    # one metric per direction (cable_yaw.analysis.objective: a metrics key or a derived name)
    metrics: list[str] = field(default_factory=lambda: ["inner_tilt_rmse_deg"])
    penalty: float = 1000.0  # P of a diverged run: J = P + P (t_end - t_div) / t_end


@dataclass
class HoverCheckConf:
    # the reference error at hover (cable_yaw.control.hover_headroom.HoverReference)
    tilt_deg: float = 5.0
    tilt_rate: float = 0.5  # rad/s
    yaw_deg: float = 5.0
    yaw_rate: float = 0.1  # rad/s


@dataclass
class CableYawOptunaConf:
    """The stock plugin's OptunaSweeperConf (the same fields, the sampler group hydra/sweeper/sampler)
    and ours: the objective and the hover check; a fixed study name."""

    _target_: str = "hydra_plugins.cable_yaw_optuna.sweeper.CableYawOptunaSweeper"
    defaults: list[Any] = field(default_factory=lambda: [{"sampler": "tpe"}])
    sampler: Any = MISSING  # hydra/sweeper/sampler=tpe | cmaes | nsgaii | motpe | random | grid
    direction: Any = "minimize"  # or a list (multi-objective), one per objective metric
    storage: Any = None  # None: sqlite:///<sweep dir>/optuna.db
    study_name: str | None = STUDY_NAME
    n_trials: int = 20  # the study's total (a resumed study counts its finished trials)
    n_jobs: int = 2  # trials asked and launched per batch
    max_failure_rate: float = 0.0  # unused: a failed trial is recorded and the study goes on
    search_space: Any = None
    params: dict[str, str] | None = None
    custom_search_space: str | None = None
    objective: ObjectiveConf = field(default_factory=ObjectiveConf)
    hover_check: HoverCheckConf | None = field(default_factory=HoverCheckConf)  # null: not checked


ConfigStore.instance().store(
    group="hydra/sweeper", name="cable_yaw_optuna", node=CableYawOptunaConf, provider="cable-yaw"
)


class SearchSpaceError(ValueError):
    """A search space or objective refused before any trial."""


def _refuse(message: str) -> None:
    from cable_yaw.cli.app import print_error

    print_error(message)
    raise SystemExit(2)


def check_distribution(name: str, dist: Any) -> None:
    """Refuse an empty or reversed range (low >= high) and a categorical without choices."""
    from optuna.distributions import CategoricalDistribution

    if isinstance(dist, CategoricalDistribution):
        if not dist.choices:
            raise SearchSpaceError(f"hydra.sweeper.params.{name}: no choices")
        return
    low, high = getattr(dist, "low", None), getattr(dist, "high", None)
    if low is None or high is None or not (math.isfinite(low) and math.isfinite(high)):
        raise SearchSpaceError(
            f"hydra.sweeper.params.{name}: bounds must be finite numbers, got {low}, {high}"
        )
    if not low < high:
        raise SearchSpaceError(
            f"hydra.sweeper.params.{name}: interval({low:g}, {high:g}) is"
            f" {'empty' if low == high else 'reversed'}; give interval(LOW, HIGH) with LOW < HIGH"
        )


def corner(space: dict[str, Any], which: str) -> dict[str, Any]:
    """The box's lower or upper corner (a categorical: its first, or its largest numeric, choice)."""
    from optuna.distributions import CategoricalDistribution

    out = {}
    for name, dist in space.items():
        if isinstance(dist, CategoricalDistribution):
            numeric = all(isinstance(c, int | float) and not isinstance(c, bool) for c in dist.choices)
            out[name] = (min if which == "low" else max)(dist.choices) if numeric else dist.choices[0]
        else:
            out[name] = dist.low if which == "low" else dist.high
    return out


class CableYawOptunaSweeper(Sweeper):
    """The stock Optuna sweeper (its search-space parsing and trial configuration, held as
    ``self.impl``) with validation, our job composition, and a resumable study."""

    def __init__(
        self,
        sampler: Any,
        direction: Any,
        storage: str | None,
        study_name: str | None,
        n_trials: int,
        n_jobs: int,
        max_failure_rate: float,
        search_space: DictConfig | None,
        custom_search_space: str | None,
        params: DictConfig | None,
        objective: DictConfig | None = None,
        hover_check: DictConfig | None = None,
    ) -> None:
        from hydra_plugins.hydra_optuna_sweeper._impl import OptunaSweeperImpl

        self.impl = OptunaSweeperImpl(
            sampler, direction, storage, study_name or STUDY_NAME, n_trials, n_jobs, max_failure_rate,
            search_space, custom_search_space, params,
        )  # fmt: skip
        self.sampler, self.storage, self.study_name = sampler, storage, study_name or STUDY_NAME
        self.n_trials, self.n_jobs = int(n_trials), max(1, int(n_jobs))
        self.direction = direction
        self.config: DictConfig | None = None
        self.launcher: Any = None
        obj = OmegaConf.to_container(objective) if objective is not None else {}
        self.metrics = [str(m) for m in obj.get("metrics", ObjectiveConf().metrics)]
        self.penalty = float(obj.get("penalty", ObjectiveConf.penalty))
        self.hover_check = OmegaConf.to_container(hover_check) if hover_check is not None else None

    def setup(self, *, hydra_context: HydraContext, task_function: TaskFunction, config: DictConfig) -> None:
        from hydra_plugins.cable_yaw_sweeper.sweeper import PrecomposedConfigLoader

        self.precomposed = PrecomposedConfigLoader(hydra_context.config_loader)
        context = HydraContext(config_loader=self.precomposed, callbacks=hydra_context.callbacks)
        self.impl.setup(hydra_context=context, task_function=task_function, config=config)
        self.config, self.launcher = config, self.impl.launcher

    def _get_directions(self) -> list[str]:
        """'minimize' / 'maximize' per objective (the config's Direction enum or plain strings)."""
        given = (
            list(self.direction)
            if isinstance(self.direction, list | tuple) or OmegaConf.is_list(self.direction)
            else [self.direction]
        )
        return [str(getattr(d, "name", d)).lower() for d in given]

    # -- before any trial ---------------------------------------------------------------------
    def _search_space(self, arguments: list[str]) -> tuple[dict[str, Any], dict[str, Any]]:
        from hydra_plugins.hydra_optuna_sweeper._impl import create_params_from_overrides

        self.impl._process_searchspace_config()
        space, fixed = {}, {}
        for arg in [
            *self.impl._parse_sweeper_params_config(),
            *arguments,
        ]:  # one at a time: errors name the key
            try:
                dists, values = create_params_from_overrides([arg])
            except (HydraException, ValueError, AssertionError, NotImplementedError) as exc:
                key = arg.partition("=")[0]
                reason = " ".join(str(exc).split()) or type(exc).__name__
                raise SearchSpaceError(f"{key} (hydra.sweeper.params): {reason}") from None
            for name, value in values.items():  # a later override of a key replaces the earlier one
                space.pop(name, None)
                fixed[name] = value
            for name, dist in dists.items():
                fixed.pop(name, None)
                space[name] = dist
        space = {**(self.impl.search_space_distributions or {}), **space}
        if not space:
            raise SearchSpaceError(
                "hydra.sweeper.params has no search space: give KEY=interval(LOW,HIGH) (tag(log, ...)) or"
                " KEY=choice(...) for at least one key"
            )
        for name, dist in space.items():
            check_distribution(name, dist)
        return space, fixed

    def _check_objective(self, n_directions: int) -> None:
        from cable_yaw.analysis.objective import check_metric_name

        for m in self.metrics:
            check_metric_name(m)
        if len(self.metrics) != n_directions:
            raise SearchSpaceError(
                f"hydra.sweeper.objective.metrics has {len(self.metrics)} metrics for {n_directions}"
                " directions (hydra.sweeper.direction): give one metric per direction"
            )
        if not (math.isfinite(self.penalty) and self.penalty > 0.0):
            raise SearchSpaceError(
                f"hydra.sweeper.objective.penalty = {self.penalty}: must be a positive number"
            )

    def _saturation(self, cfg: DictConfig) -> str | None:
        """Why a composed trial config saturates the rotors at hover, or None (or not checked)."""
        if self.hover_check is None:
            return None
        from cable_yaw.cli.app import to_run_config
        from cable_yaw.control.hover_headroom import HoverReference, hover_saturation
        from cable_yaw.params import make_plant_params

        run_cfg = to_run_config(cfg)
        return hover_saturation(
            run_cfg.gains, make_plant_params(run_cfg.plant), HoverReference(**self.hover_check)
        )

    def _trial_config(self, compose: Any, overrides: list[str]) -> tuple[DictConfig | None, str | None]:
        from cable_yaw.cli.app import check_sweep_job

        cfg, reason = check_sweep_job(functools.partial(compose, overrides))
        if cfg is not None:
            reason = self._saturation(cfg)
        return (cfg, None) if reason is None else (None, reason)

    def _signature(self, space: dict[str, Any], fixed: dict[str, Any], directions: list[str]) -> str:
        return json.dumps(
            {
                "space": {k: repr(v) for k, v in sorted(space.items())},
                "fixed": {k: str(v) for k, v in sorted(fixed.items())},
                "objective": {"metrics": self.metrics, "penalty": self.penalty, "directions": directions},
            },
            sort_keys=True,
        )

    # -- the sweep ----------------------------------------------------------------------------
    def sweep(self, arguments: list[str]) -> None:
        from hydra_plugins.cable_yaw_sweeper.sweeper import JobComposer, _hold_sweep_dir, _undo_if_no_job_ran

        assert self.config is not None and self.launcher is not None
        directions = self._get_directions()
        compose = JobComposer(self.precomposed.loader, self.config)
        try:
            space, fixed = self._search_space(list(arguments))
            self._check_objective(len(directions))
            fixed_ov = [f"{k}={v}" for k, v in fixed.items()]
            for which in ("low", "high"):  # every value the box reaches is within what the config allows
                values = corner(space, which)
                cfg, reason = self._trial_config(
                    compose, [*fixed_ov, *(f"{k}={v}" for k, v in values.items())]
                )
                if reason is not None:
                    shown = ", ".join(
                        f"{k}={v:g}" if isinstance(v, float) else f"{k}={v}" for k, v in values.items()
                    )
                    raise SearchSpaceError(f"the search space's {which} corner ({shown}): {reason}")
        except (SearchSpaceError, ValueError) as exc:
            _refuse(str(exc))
        sweep_dir = Path(self.config.hydra.sweep.dir)
        signature = self._signature(space, fixed, directions)
        try:
            with _hold_sweep_dir(sweep_dir), _undo_if_no_job_ran(sweep_dir):
                OmegaConf.save(self.config, sweep_dir / "multirun.yaml")
                study = self._open_study(sweep_dir, directions, signature)
                self._run_trials(study, space, fixed, compose, sweep_dir)
                self._save_results(study, directions, sweep_dir)
        finally:
            self.precomposed.close()

    def _open_study(self, sweep_dir: Path, directions: list[str], signature: str) -> Any:
        import optuna
        from optuna.trial import TrialState

        storage = self.storage or f"sqlite:///{(sweep_dir / STUDY_FILE).resolve()}"
        study = optuna.create_study(
            study_name=self.study_name, storage=storage, sampler=self.sampler, directions=directions,
            load_if_exists=True,
        )  # fmt: skip
        old = study.user_attrs.get("signature")
        if old is None:
            study.set_user_attr("signature", signature)
        elif old != signature:
            _refuse(
                f"{storage}: the study {self.study_name!r} there was made with another search space or"
                f" objective ({old}); resume it with the same one, or give another hydra.sweep.dir"
            )
        for t in study.get_trials(deepcopy=False, states=(TrialState.RUNNING, TrialState.WAITING)):
            # left by a killed or interrupted sweep: not a result, and not counted
            study._storage.set_trial_user_attr(t._trial_id, "interrupted", True)
            study._storage.set_trial_state(t._trial_id, TrialState.FAIL)
        done = self._finished(study)
        log.info(
            f"Study {self.study_name!r} in {storage}: {done} of {self.n_trials} trials done;"
            f" sampler {type(self.sampler).__name__}, directions {directions}"
        )
        return study

    @staticmethod
    def _finished(study: Any) -> int:
        """Trials that count toward n_trials: finished ones, except those an interrupt ended."""
        from optuna.trial import TrialState

        states = (TrialState.COMPLETE, TrialState.PRUNED, TrialState.FAIL)
        return sum(
            1 for t in study.get_trials(deepcopy=False, states=states) if not t.user_attrs.get("interrupted")
        )

    def _run_trials(self, study: Any, space: dict, fixed: dict, compose: Any, sweep_dir: Path) -> None:
        from optuna.trial import TrialState

        from cable_yaw.analysis.objective import ObjectiveError, objective_values

        while (done := self._finished(study)) < self.n_trials:
            trials = [study.ask() for _ in range(min(self.n_jobs, self.n_trials - done))]
            told: set[int] = set()
            try:
                jobs, runnable = [], []
                for trial, overrides in zip(
                    trials, self.impl._configure_trials(trials, space, fixed), strict=True
                ):
                    cfg, reason = self._trial_config(compose, list(overrides))
                    if cfg is None:
                        trial.set_user_attr("refused", reason)
                        study.tell(trial, state=TrialState.PRUNED)
                        told.add(trial.number)
                        print(f"[trial {trial.number}] refused: {reason}")
                        continue
                    with open_dict(cfg.hydra):
                        cfg.hydra.sweep.subdir = str(
                            trial.number
                        )  # the trial's folder, whatever the job index
                    self.precomposed.keep(list(overrides), cfg)
                    jobs.append(list(overrides))
                    runnable.append(trial)
                if not jobs:
                    continue
                returns = self.launcher.launch(jobs, initial_job_idx=runnable[0].number)
                for trial, ret in zip(runnable, returns, strict=True):
                    job_dir = sweep_dir / str(trial.number)
                    trial.set_user_attr("job_dir", job_dir.name)
                    try:
                        _ = ret.return_value  # raises what the task raised
                        metrics = json.loads((job_dir / "metrics.json").read_text(encoding="utf-8"))
                        trial.set_user_attr("status", str(metrics.get("status")))
                        values = objective_values(metrics, self.metrics, self.penalty)
                    except (ObjectiveError, OSError, ValueError, KeyError, TypeError) as exc:
                        trial.set_user_attr("reason", " ".join(str(exc).split()))
                        study.tell(trial, state=TrialState.FAIL)
                        log.warning(f"[trial {trial.number}] failed: {exc}")
                    else:
                        study.tell(trial, values if len(values) > 1 else values[0])
                    told.add(trial.number)
            except BaseException:  # Ctrl-C or a launcher error: the trials of this batch are not results
                for trial in trials:
                    if trial.number not in told:
                        trial.set_user_attr("interrupted", True)
                        study.tell(trial, state=TrialState.FAIL)
                raise

    def _save_results(self, study: Any, directions: list[str], sweep_dir: Path) -> None:
        from optuna.trial import TrialState

        complete = study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,))
        if not complete:
            log.warning("No trial completed: no best trial")
            return
        if len(directions) < 2:
            best = study.best_trial
            results = {
                "name": "optuna",
                "best_trial": best.number,
                "best_params": best.params,
                "best_value": best.value,
            }
            log.info(f"Best trial {best.number}: value {best.value}, params {best.params}")
        else:
            front = [{"trial": t.number, "params": t.params, "values": t.values} for t in study.best_trials]
            results = {"name": "optuna", "solutions": front}
            log.info(f"{len(front)} Pareto-optimal trials")
        OmegaConf.save(OmegaConf.create(results), sweep_dir / "optimization_results.yaml")


__all__ = ["STUDY_FILE", "STUDY_NAME", "CableYawOptunaSweeper", "check_distribution", "corner"]
