"""Hydra's basic sweeper, composing each job once.

Hydra composes every job of a sweep twice (the sweeper checks that it composes, the launcher composes it
again to run it). This sweeper composes and validates every job (:func:`cable_yaw.cli.app.validate_sweep_job`)
before it creates the sweep directory or runs anything, keeps the composed configs, and hands them to
the launcher through a config loader that returns the kept config for a job's overrides instead of
composing it again. Jobs that differ from an already composed job only in plain values (``key=value``
of a key that is not a config group; the usual gain or parameter sweep) are not composed at all: they
are that job's config with Hydra's own override step applied to the new values
(:class:`JobComposer`), which a full composition of the second job of every such family checks.
Everything else (``params``, ``max_batch_size``, batches, ``multirun.yaml``) is
:class:`~hydra._internal.core_plugins.basic_sweeper.BasicSweeper`'s. The module lives in the
``hydra_plugins`` namespace package because Hydra only instantiates plugins found there.
"""

import contextlib
import functools
import hashlib
import logging
import pickle
import shutil
import sys
import tempfile
import threading
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from hydra._internal.config_loader_impl import ConfigLoaderImpl, get_overrides_dirname
from hydra._internal.core_plugins.basic_sweeper import BasicSweeper
from hydra.core.config_loader import ConfigLoader
from hydra.core.config_store import ConfigStore
from hydra.core.override_parser.overrides_parser import OverridesParser
from hydra.core.override_parser.types import Override
from hydra.core.utils import JobReturn
from hydra.types import HydraContext, TaskFunction
from omegaconf import DictConfig, OmegaConf, open_dict

from hydra_plugins.cable_yaw_sweeper import monte_carlo as mc


@dataclass
class CableYawSweeperConf:
    _target_: str = "hydra_plugins.cable_yaw_sweeper.sweeper.CableYawSweeper"
    max_batch_size: int | None = None
    params: dict[str, str] | None = None
    mc: dict[str, Any] | None = None  # a Monte Carlo campaign (cable_yaw.monte_carlo, experiment=monte_carlo)


ConfigStore.instance().store(
    group="hydra/sweeper", name="cable_yaw", node=CableYawSweeperConf, provider="cable-yaw"
)
log = logging.getLogger(__name__)


class PrecomposedConfigLoader(ConfigLoader):
    """Hydra's config loader, except that ``load_sweep_config`` hands out (once) the config kept for
    exactly those overrides, and composes only a job it does not hold.

    The configs are kept pickled (a composed config is ~0.4 MB as objects, ~24 kB pickled). Parallel
    launchers (joblib, submitit) pickle the launcher and this loader with every job they ship to a
    worker: the first time that happens the kept configs are written to a temporary directory, one file
    per job, and what is pickled is only that directory's name, so each worker reads its own job's
    config. A worker that cannot see the directory (another machine) composes the job itself.
    """

    def __init__(self, loader: ConfigLoader) -> None:
        self.loader = loader
        self._kept: dict[tuple[str, ...], list[bytes]] = {}  # a list: a sweep may repeat a job
        self._spill_dir: str | None = None
        self._lock = threading.Lock()  # joblib may pickle from a thread of its own

    def keep(self, sweep_overrides: list[str], config: DictConfig) -> None:
        blob = pickle.dumps(config, protocol=pickle.HIGHEST_PROTOCOL)
        self._kept.setdefault(tuple(sweep_overrides), []).append(blob)

    def load_sweep_config(self, master_config: DictConfig, sweep_overrides: list[str]) -> DictConfig:
        key = tuple(sweep_overrides)
        with self._lock:
            kept = self._kept.get(key)
            blob = kept.pop() if kept else None
            if kept == []:
                del self._kept[key]
        if blob is None and self._spill_dir is not None:
            try:
                blob = (Path(self._spill_dir) / _file_name(key)).read_bytes()
            except OSError:
                pass
        if blob is None:
            return self.loader.load_sweep_config(master_config, sweep_overrides)
        return pickle.loads(blob)

    def close(self) -> None:
        """Forget the kept configs and remove their directory (in the process that kept them)."""
        with self._lock:
            self._kept.clear()
            if self._spill_dir is not None:
                shutil.rmtree(self._spill_dir, ignore_errors=True)
                self._spill_dir = None

    def __getstate__(self) -> dict[str, Any]:
        with self._lock:
            if self._kept and self._spill_dir is None:
                spill_dir = tempfile.mkdtemp(prefix="cable-yaw-sweep-")
                for key, blobs in self._kept.items():
                    (Path(spill_dir) / _file_name(key)).write_bytes(blobs[0])
                self._spill_dir = spill_dir
                self._kept.clear()
            return {"loader": self.loader, "spill_dir": self._spill_dir}

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.loader = state["loader"]
        self._kept = {}
        self._spill_dir = state["spill_dir"]
        self._lock = threading.Lock()

    def __getattr__(self, name: str) -> Any:  # anything else a launcher may use of the real loader
        if name.startswith("_") or name == "loader":
            raise AttributeError(name)
        return getattr(self.loader, name)

    def load_configuration(self, *args: Any, **kwargs: Any) -> DictConfig:
        return self.loader.load_configuration(*args, **kwargs)

    def get_search_path(self) -> Any:
        return self.loader.get_search_path()

    def get_sources(self) -> Any:
        return self.loader.get_sources()

    def list_groups(self, parent_name: str) -> Any:
        return self.loader.list_groups(parent_name)

    def get_group_options(self, *args: Any, **kwargs: Any) -> Any:
        return self.loader.get_group_options(*args, **kwargs)

    def compute_defaults_list(self, *args: Any, **kwargs: Any) -> Any:
        return self.loader.compute_defaults_list(*args, **kwargs)


def _file_name(sweep_overrides: tuple[str, ...]) -> str:
    return hashlib.sha256("\0".join(sweep_overrides).encode()).hexdigest() + ".pkl"


class JobComposer:
    """Each job's config, as ``loader.load_sweep_config(master, job)`` would compose it, at a
    fraction of the cost for the jobs of a value sweep.

    A job's *family* is its sequence of overrides with the values of its plain ones left out (a
    plain override is ``key=value`` on a key that is not a config group, outside ``hydra``, with a
    non-mapping value; anything else - group choices, ``+``/``++``/``~``, packages - is part of the
    family). The first job of a family is composed by Hydra. The others are derived from it: its
    config, with Hydra's own override step (``ConfigLoaderImpl._apply_overrides_to_config``) applied
    to their plain values, and the ``hydra.overrides.task`` and ``hydra.job.override_dirname`` that
    composing them would set. The second job of a family is derived *and* composed, and the two must
    be equal; if they are not, every job of that family is composed (``fallbacks`` counts them).
    """

    check_every_job = False  # tests: compose and compare every derived job (mismatches in .mismatches)
    mismatches: list[list[str]] = []

    def __init__(self, loader: ConfigLoader, master: DictConfig) -> None:
        self.loader, self.master = loader, master
        self.parser = OverridesParser.create(config_loader=loader)
        self.groups = {str(k) for k in master.hydra.runtime.choices.keys()} | set(loader.list_groups(""))
        self._families: dict[tuple, list] = {}  # family -> [first job's pickled config, checked?]
        self.composed = self.derived = self.fallbacks = 0

    def __call__(self, job: list[str]) -> DictConfig:
        parsed = self.parser.parse_overrides(job)
        family = self._family(parsed)
        entry = self._families.get(family)
        if entry is None or entry[1] is None:  # a first job, or a family that failed its check
            cfg = self._compose(job)
            if entry is None:
                self._families[family] = [pickle.dumps(cfg, protocol=pickle.HIGHEST_PROTOCOL), False]
            return cfg
        derived = self._derive(entry[0], parsed)
        if not entry[1] or self.check_every_job:
            composed = self._compose(job)
            same = OmegaConf.to_container(derived, resolve=False) == OmegaConf.to_container(
                composed, resolve=False
            )
            entry[1] = True if same else None
            if not same:
                JobComposer.mismatches.append(list(job))
                log.debug(f"Derived config of {job} differs from its composition: composing its family")
                self.fallbacks += 1
            return composed
        self.derived += 1
        return derived

    def _compose(self, job: list[str]) -> DictConfig:
        self.composed += 1
        return self.loader.load_sweep_config(self.master, job)

    def _plain(self, o: Override) -> bool:
        if o.is_add() or o.is_force_add() or o.is_delete() or o.package is not None or o.is_hydra_override():
            return False
        if o.key_or_group in self.groups or o.key_or_group.split(".")[0] == "hydra":
            return False
        return not isinstance(o.value(), dict)

    def _family(self, parsed: list[Override]) -> tuple:
        return tuple(("=", o.key_or_group) if self._plain(o) else o.input_line for o in parsed)

    def _derive(self, first: bytes, parsed: list[Override]) -> DictConfig:
        cfg = pickle.loads(first)
        ConfigLoaderImpl._apply_overrides_to_config([o for o in parsed if self._plain(o)], cfg)
        app = [o for o in parsed if not o.is_hydra_override()]
        with open_dict(cfg.hydra):
            cfg.hydra.overrides.task = [o.input_line for o in app]
            dirname = cfg.hydra.job.config.override_dirname
            cfg.hydra.job.override_dirname = get_overrides_dirname(
                overrides=app,
                kv_sep=dirname.kv_sep,
                item_sep=dirname.item_sep,
                exclude_keys=dirname.exclude_keys,
            )
        OmegaConf.copy_cache(from_config=self.master, to_config=cfg)
        return cfg


SWEEP_LOCK = ".sweep.lock"


@contextlib.contextmanager
def _hold_sweep_dir(sweep_dir: Path) -> Any:
    """Hold the sweep folder for the whole sweep: a second sweep into it (another process) is
    refused with one line and exit status 2 before it writes anything there."""
    from cable_yaw.runs.locks import RunDirBusy, lock_run_dir

    try:
        with lock_run_dir(sweep_dir, SWEEP_LOCK):
            yield
    except RunDirBusy as exc:
        print(f"cable-yaw: error: {exc}", file=sys.stderr)
        raise SystemExit(2) from None


@contextlib.contextmanager
def _undo_if_no_job_ran(sweep_dir: Path) -> Any:
    """A sweep that fails before any job ran (e.g. a launcher option the launcher refuses when it
    starts: ``hydra.launcher.n_jobs=0``) leaves nothing behind in a sweep folder it created."""
    created = not any(p.name != SWEEP_LOCK for p in sweep_dir.iterdir())
    try:
        yield
    except Exception:
        if created and not any(p.is_dir() for p in sweep_dir.iterdir()):
            for name in ("multirun.yaml", SWEEP_LOCK):
                (sweep_dir / name).unlink(missing_ok=True)
            with contextlib.suppress(OSError):
                sweep_dir.rmdir()
        raise


class CableYawSweeper(BasicSweeper):
    """BasicSweeper that composes and validates every job once, before anything is created or run.
    With ``mc`` (a Monte Carlo spec) its jobs are the conditions of a campaign (``monte_carlo.py``)."""

    def __init__(self, max_batch_size: int | None, params: dict[str, str] | None = None, mc: Any = None):
        super().__init__(max_batch_size=max_batch_size, params=params)
        self.mc = mc

    def setup(self, *, hydra_context: HydraContext, task_function: TaskFunction, config: DictConfig) -> None:
        self.precomposed = PrecomposedConfigLoader(hydra_context.config_loader)
        context = HydraContext(config_loader=self.precomposed, callbacks=hydra_context.callbacks)
        super().setup(hydra_context=context, task_function=task_function, config=config)

    def sweep(self, arguments: list[str]) -> Any:
        from cable_yaw.cli.app import validate_sweep_job

        assert self.config is not None and self.launcher is not None and self.hydra_context is not None
        parser = OverridesParser.create(config_loader=self.precomposed.loader)
        overrides = parser.parse_overrides([*self._parse_config(), *arguments])
        self.overrides = self.split_arguments(overrides, self.max_batch_size)
        mc_spec = mc.spec_of(self.mc)
        if mc_spec is not None:  # the sweep's jobs are the campaign's conditions
            conditions = [list(job) for batch in self.overrides for job in batch]
            self.overrides = mc.batches(mc.campaign_jobs(mc_spec, conditions), self.max_batch_size)
        # resolve the sweep dir (${now:...}) in the master config first: every job copies its resolver cache
        sweep_dir = Path(self.config.hydra.sweep.dir)
        compose = JobComposer(self.precomposed.loader, self.config)
        try:
            tic = time.perf_counter()
            if mc_spec is not None:
                mc.check_supports(mc_spec, conditions, lambda job, why: validate_sweep_job(
                    functools.partial(compose, job), context=why))  # fmt: skip
            jobs = [list(job) for batch in self.overrides for job in batch]
            for job in jobs:  # every job of every batch, before anything is created or run
                self.precomposed.keep(job, validate_sweep_job(functools.partial(compose, job)))
            log.debug(
                f"Validated {len(jobs)} jobs in {time.perf_counter() - tic:.2f} s"
                f" ({compose.composed} composed, {compose.derived} derived,"
                f" {compose.fallbacks} families composed in full)"
            )
            with _hold_sweep_dir(sweep_dir), _undo_if_no_job_ran(sweep_dir):
                OmegaConf.save(self.config, sweep_dir / "multirun.yaml")
                if mc_spec is not None:
                    mc.write_manifest(sweep_dir, mc_spec, conditions)
                returns: list[list[JobReturn]] = []
                initial_job_idx = 0
                while not self.is_done():
                    batch = self.get_job_batch()
                    results = self.launcher.launch(batch, initial_job_idx=initial_job_idx)
                    for r in results:
                        _ = r.return_value  # raises if the job failed (as BasicSweeper)
                    initial_job_idx += len(batch)
                    returns.append(list(results))
                return returns
        finally:
            self.precomposed.close()
