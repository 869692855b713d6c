"""Hydra's basic sweeper, composing each job once.

Hydra composes every job of a sweep twice (the sweeper checks that it composes, the launcher composes it
again to run it). This sweeper composes and validates every job (:func:`cable_yaw.cli.validate_sweep_job`)
before it creates the sweep directory or runs anything, keeps the composed configs, and hands them to
the launcher through a config loader that returns the kept config for a job's overrides instead of
composing it again. Everything else (``params``, ``max_batch_size``, batches, ``multirun.yaml``) is
:class:`~hydra._internal.core_plugins.basic_sweeper.BasicSweeper`'s. The module lives in the
``hydra_plugins`` namespace package because Hydra only instantiates plugins found there.
"""

import functools
import hashlib
import logging
import pickle
import shutil
import tempfile
import threading
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from hydra._internal.core_plugins.basic_sweeper import BasicSweeper
from hydra.core.config_loader import ConfigLoader
from hydra.core.config_store import ConfigStore
from hydra.core.override_parser.overrides_parser import OverridesParser
from hydra.core.utils import JobReturn
from hydra.types import HydraContext, TaskFunction
from omegaconf import DictConfig, OmegaConf


@dataclass
class CableYawSweeperConf:
    _target_: str = "hydra_plugins.cable_yaw_sweeper.sweeper.CableYawSweeper"
    max_batch_size: int | None = None
    params: dict[str, str] | None = None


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


class CableYawSweeper(BasicSweeper):
    """BasicSweeper that composes and validates every job once, before anything is created or run."""

    def setup(self, *, hydra_context: HydraContext, task_function: TaskFunction, config: DictConfig) -> None:
        self.precomposed = PrecomposedConfigLoader(hydra_context.config_loader)
        context = HydraContext(config_loader=self.precomposed, callbacks=hydra_context.callbacks)
        super().setup(hydra_context=context, task_function=task_function, config=config)

    def sweep(self, arguments: list[str]) -> Any:
        from cable_yaw.cli import validate_sweep_job

        assert self.config is not None and self.launcher is not None and self.hydra_context is not None
        parser = OverridesParser.create(config_loader=self.precomposed.loader)
        overrides = parser.parse_overrides([*self._parse_config(), *arguments])
        self.overrides = self.split_arguments(overrides, self.max_batch_size)
        # resolve the sweep dir (${now:...}) in the master config first: every job copies its resolver cache
        sweep_dir = Path(self.config.hydra.sweep.dir)
        compose = self.precomposed.loader.load_sweep_config
        try:
            tic = time.perf_counter()
            jobs = [list(job) for batch in self.overrides for job in batch]
            for job in jobs:  # every job of every batch, before anything is created or run
                self.precomposed.keep(job, validate_sweep_job(functools.partial(compose, self.config, job)))
            log.debug(f"Composed and validated {len(jobs)} jobs in {time.perf_counter() - tic:.2f} s")
            sweep_dir.mkdir(parents=True, exist_ok=True)
            OmegaConf.save(self.config, sweep_dir / "multirun.yaml")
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
